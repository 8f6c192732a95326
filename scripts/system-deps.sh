#!/usr/bin/env bash
# Debian packages every build needs, installed when missing (fresh machines, CI).
#
#   scripts/system-deps.sh
set -euo pipefail

# BLAS and LAPACK for the SDP cones of drake-core's sum-of-squares layer (clarabel): nothing
# links them at build time; core/lazy-blas opens the system's liblapack.so.3 and libblas.so.3
# (OpenBLAS here) on the first SDP, so only the run-time libraries are needed.
have_lib() { ldconfig -p | grep -q "$1"; }
if ! have_lib 'liblapack.so.3 ' || ! have_lib 'libblas.so.3 '; then
    echo "[deps] installing Debian's libopenblas0 (BLAS/LAPACK for clarabel's SDP cones)"
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get install -y --no-install-recommends libopenblas0 \
        || { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends \
            libopenblas0; }
fi
