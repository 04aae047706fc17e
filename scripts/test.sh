#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (README's test command).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh
(cd "${BUILD_DIR:-build}" && ctest --output-on-failure -j2 --timeout 900)

# The whole suite again under AddressSanitizer + UndefinedBehaviorSanitizer (issue 9):
# build-asan, -O1 -g1 (line tables: reports name file and line; full -g doubled the build's
# time), any report fails its test. hgp-bench is left out: it is no test. A unity build (the
# release tree above is not, so both ways of compiling are checked). HGP_TEST_ASAN=0 leaves
# the suite out (and says so).
if [ "${HGP_TEST_ASAN:-1}" != 0 ]; then
  BUILD_DIR=build-asan scripts/build.sh -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1" \
    "-DCMAKE_C_FLAGS_DEBUG=-O1 -g1" -DHGP_SANITIZE=ON -DHGP_BUILD_BENCH=OFF -DHGP_UNITY_BUILD=ON
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
     UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j2 --timeout 900)
else
  echo "test: HGP_TEST_ASAN=0: the ASan + UBSan suite was NOT run"
fi

# A short libFuzzer run of every target (clang, build-fuzz); HGP_TEST_FUZZ_SECONDS=0 leaves it out.
FUZZ_SECONDS=${HGP_TEST_FUZZ_SECONDS:-30}
if [ "$FUZZ_SECONDS" != 0 ]; then
  scripts/fuzz.sh "$FUZZ_SECONDS"
else
  echo "test: HGP_TEST_FUZZ_SECONDS=0: the fuzz targets were NOT run"
fi
