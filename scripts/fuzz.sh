#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang (ASan + UBSan, in ${FUZZ_BUILD_DIR:-build-fuzz})
# and runs each for SECONDS (default 60) from its seed corpus in tests/fuzz/corpus/<target>/,
# seeded (-seed=1). New inputs go to BUILD/fuzz-corpus/<target>/ (fresh each run), crashes to
# BUILD/fuzz-artifacts/. Prints executions, coverage (cov, ft) and crashes per target; exits
# non-zero if any target crashed, leaked or timed out.
# usage: scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}
shift || true
BUILD=${FUZZ_BUILD_DIR:-build-fuzz}
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(fuzz_model_load fuzz_request_validator fuzz_lcm_frames fuzz_trial_csv fuzz_scenario_json)
SAN="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# -g1: line tables are all a crash report needs, and full debug info doubles the compile time.
source scripts/compiler_cache.sh
hgp_cache_flags "$PWD"
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHGP_FUZZ=ON "${HGP_CACHE_FLAGS[@]}" \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_C_FLAGS="$SAN" -DCMAKE_CXX_FLAGS="$SAN" >/dev/null
cmake --build "$BUILD" -j2 --target fuzz_targets
rm -rf "$BUILD/fuzz-artifacts"
mkdir -p "$BUILD/fuzz-artifacts"
# One target's run; its rc goes to BUILD/fuzz-T.rc.
run_target() {
  local t=$1 work="$BUILD/fuzz-corpus/$1" log="$BUILD/fuzz-$1.log"
  rm -rf "$work"
  mkdir -p "$work"
  echo "fuzz: $t for ${SECONDS_EACH} s (log $log)"
  set +e
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$BUILD/bin/$t" -seed=1 -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$BUILD/fuzz-artifacts/$t-" \
    "$work" "tests/fuzz/corpus/$t" >"$log" 2>&1
  echo $? >"$BUILD/fuzz-$t.rc"
  set -e
}
# Two targets at a time (one a core): each still fuzzes for SECONDS_EACH.
JOBS=${HGP_FUZZ_JOBS:-2}
running=0
for t in "${TARGETS[@]}"; do
  run_target "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait -n; running=$((running - 1)); fi
done
wait
status=0
summary=()
for t in "${TARGETS[@]}"; do
  work="$BUILD/fuzz-corpus/$t"
  log="$BUILD/fuzz-$t.log"
  rc=$(cat "$BUILD/fuzz-$t.rc" 2>/dev/null || echo 99)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  crashes=$(ls "$BUILD/fuzz-artifacts/" 2>/dev/null | grep -c "^$t-" || true)
  line="$t: rc $rc, ${execs:-?} execs, cov ${cov:-?}, ft ${ft:-?}, corpus $(ls "$work" | wc -l) new, artifacts $crashes"
  summary+=("$line")
  if [ "$rc" -ne 0 ]; then
    status=1
    echo "fuzz: $t FAILED:"; grep -E "ERROR|SUMMARY|runtime error|Test unit written" "$log" | head -20 || true
  fi
done
printf 'fuzz summary (%s s each, -seed=1, %s at a time):\n' "$SECONDS_EACH" "$JOBS"
printf '  %s\n' "${summary[@]}"
exit $status
