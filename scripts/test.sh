#!/usr/bin/env bash
# Runs every test of the repository: installs the Python harness the cross-tool tests need
# (target/pyenv: fmpy, ecospy, pythonfmu, pydrake, python-control, scipy; Debian's libtbb12),
# then the Rust tests of every crate (unit, integration and doc tests), then the lints.
#
#   scripts/test.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# BLAS and LAPACK for the SDP cones of drake-core's sum-of-squares layer (clarabel): the
# linker needs libblas.so and liblapack.so (.cargo/config.toml links them); OpenBLAS makes
# them fast at run time.
have_lib() { [ "$(cc -print-file-name="$1")" != "$1" ]; }
if ! have_lib libblas.so || ! have_lib liblapack.so; then
    echo "[test] installing Debian's libblas-dev liblapack-dev libopenblas0 (BLAS/LAPACK for clarabel)"
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get install -y --no-install-recommends libblas-dev liblapack-dev libopenblas0 \
        || { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends \
            libblas-dev liblapack-dev libopenblas0; }
fi

scripts/python-env.sh
export DRAKE_PYTHON="$PWD/target/pyenv/bin/python"

echo "[test] cargo fmt --check"
cargo fmt --all -- --check
echo "[test] cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
echo "[test] cargo test"
cargo test --workspace --release
echo "[test] cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
echo "[test] all passed"
