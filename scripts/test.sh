#!/usr/bin/env bash
# Runs every test of the repository: installs the Python harness the cross-tool tests need
# (target/pyenv: fmpy, ecospy, pythonfmu, pydrake, python-control, scipy; Debian's libtbb12),
# then the Rust tests of every crate (unit, integration and doc tests), the Python package's
# tests (scripts/python-package.sh: a fresh venv, pip install ./python, pytest), then the docs.
#
#   scripts/test.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

start=$SECONDS
# Each step's line says how long the run has taken so far.
step() { printf '[test] %s (at %dm%02ds)\n' "$1" $(((SECONDS - start) / 60)) $(((SECONDS - start) % 60)); }

scripts/system-deps.sh
scripts/python-env.sh
export DRAKE_PYTHON="$PWD/target/pyenv/bin/python"

step "cargo fmt --check"
cargo fmt --all -- --check
step "cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
# `drake` and the FMU runtimes, which the tests' `drake_bin()` and the Python package's step
# use, are built here by the same command as theirs (so they find them fresh), with
# drake-python selected: `cargo test --workspace` unifies pyo3's and numpy's features into the
# shared dependencies (syn, num-complex, matrixmultiply), and a build without drake-python
# would compile drake-core and its dependencies a second time (2-3 minutes on 2 cores).
# PYO3_BUILD_EXTENSION_MODULE: drake-python's library is built as maturin builds it, without
# linking libpython.
step "building the tests, drake and the FMU runtimes (release; the first build takes a few minutes)"
cargo test --workspace --release --no-run
PYO3_BUILD_EXTENSION_MODULE=1 cargo build --release \
    -p drake-cli -p drake-fmu-runtime-cdylib -p drake-fmu-composite -p drake-python
step "cargo test (the cross-tool tests print their steps with: cargo test -- --nocapture)"
cargo test --workspace --release
step "the Python package: pip install ./python into a fresh venv, pytest"
scripts/python-package.sh
step "cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
step "all passed"
