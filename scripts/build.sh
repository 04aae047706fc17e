#!/usr/bin/env bash
# Configures and builds hgp into ${BUILD_DIR:-build} with two jobs, through ccache when it is
# there (compiler_cache.sh; HGP_CCACHE=0 compiles everything afresh).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
source scripts/compiler_cache.sh
hgp_cache_flags "$PWD"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "${HGP_CACHE_FLAGS[@]}" "$@" >/dev/null
cmake --build "$BUILD_DIR" -j2
