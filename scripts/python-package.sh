#!/usr/bin/env bash
# Builds the Python package (python/: drake_fmu, maturin + pyo3) and installs it with pip into
# a fresh venv under target/, then runs its tests (python/tests, pytest) there.
#
#   scripts/python-package.sh        # prints pytest's result line last
#
# The venv gets only the pins of scripts/requirements.txt the package and its tests need
# (maturin, numpy, pandas, dask, distributed, pytest, fmpy), then `pip install ./python`
# without build isolation (the pinned maturin builds it). The tests export the example FMUs
# through the package and compare with the workspace's drake binary, so the binary and the
# runtime libraries are built first.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

log() { printf '[python-package] %s\n' "$*"; }
venv="target/python-package-venv"
base_python="${PYTHON:-python3}"

# The command of scripts/test.sh's build step (drake-python selected for the same features as
# `cargo test --workspace`, see there), so after it this build is fresh.
log "cargo build --release -p drake-cli -p drake-fmu-runtime-cdylib -p drake-fmu-composite -p drake-python"
PYO3_BUILD_EXTENSION_MODULE=1 cargo build --release --quiet \
    -p drake-cli -p drake-fmu-runtime-cdylib -p drake-fmu-composite -p drake-python

log "fresh venv at $venv"
rm -rf "$venv"
"$base_python" -m venv "$venv"
pins=$(grep -E '^(maturin|numpy|pandas|dask|distributed|pytest|fmpy)==' scripts/requirements.txt)
# shellcheck disable=SC2086  # one argument per pin
"$venv/bin/python" -m pip install --no-input --progress-bar off --quiet $pins
log "pip install ./python"
# Without build isolation maturin runs from the venv: put its bin/ on PATH.
PATH="$PWD/$venv/bin:$PATH" "$venv/bin/python" -m pip install --no-input --progress-bar off --quiet \
    --no-build-isolation ./python
log "pytest python/tests"
DRAKE_BIN="$PWD/target/release/drake" "$venv/bin/python" -m pytest python/tests -q -p no:cacheprovider
