#!/bin/sh
# Issue 16 through the programs: an output path that is not a regular file is refused, not
# replaced (hgp-train fit --out, eval --json and --plot, hgp-sim --out DIR, hgp-client --out);
# inputs that are devices or FIFOs are refused at once (hgp-train inspect); a CSV of a million
# columns is refused on its header with the cap; a flag missing its value says so. Nothing here
# sends LCM traffic: hgp-client refuses its --out before it opens LCM. fit --select refuses
# a missing scenario and too few trials for its folds.
# usage: test_program_files.sh BIN_DIR FIXTURE_PROGRAM
set -eu
BIN=$1
FIXTURE=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
pass() { echo "ok: $*"; }
# Runs a command that must fail within 20 s with exit $1 (any non-zero when "any") and a
# one-line message containing $2 on stderr; then the FIFO must still be a FIFO.
refuses() {
  want_rc=$1 text=$2; shift 2
  set +e
  timeout 20 "$@" >"$T/out" 2>"$T/err"; rc=$?
  set -e
  [ $rc -ne 0 ] && [ $rc -ne 124 ] || fail "$*: rc $rc (124 = hung), $(cat "$T/err")"
  [ "$want_rc" = any ] || [ $rc -eq "$want_rc" ] || fail "$*: rc $rc, expected $want_rc: $(cat "$T/err")"
  grep -q -- "$text" "$T/err" || fail "$*: no '$text' in: $(cat "$T/err")"
  [ "$(wc -l <"$T/err")" -eq 1 ] || fail "$*: not one line: $(cat "$T/err")"
}
"$FIXTURE" "$T/model.hgp" "$T/scenario.json" 1
mkfifo "$T/fifo"

refuses any "fifo: is a FIFO; refusing to replace it" "$BIN/hgp-train" fit --data "$T/none.csv" --out "$T/fifo"
[ -p "$T/fifo" ] || fail "fit replaced the FIFO"
pass "fit --out FIFO refused"

mkdir "$T/sim"
mkfifo "$T/sim/D15_train.csv"
refuses any "D15_train.csv: is a FIFO; refusing to replace it" "$BIN/hgp-sim" sliding-mass --out "$T/sim"
[ -p "$T/sim/D15_train.csv" ] || fail "hgp-sim replaced the FIFO"
[ -z "$(find "$T/sim" -name '.tmp-*')" ] || fail "hgp-sim left a temporary"
pass "hgp-sim --out DIR with a FIFO in it refused"

"$BIN/hgp-sim" sliding-mass --out "$T/data" >/dev/null
for flag in --json --plot --plot-calibration; do
  refuses any "fifo: is a FIFO; refusing to replace it" "$BIN/hgp-train" eval --model "$T/model.hgp" \
    --test "$T/data/D15_test.csv" --scenario "$T/scenario.json" $flag "$T/fifo"
  [ -p "$T/fifo" ] || fail "eval $flag replaced the FIFO"
done
pass "eval --json, --plot and --plot-calibration FIFO refused"

refuses 2 "fifo: is a FIFO; refusing to replace it" "$BIN/hgp-client" --scenario "$T/scenario.json" --out "$T/fifo"
[ -p "$T/fifo" ] || fail "hgp-client replaced the FIFO"
pass "hgp-client --out FIFO refused"

refuses 2 "--select needs --scenario S.json" "$BIN/hgp-train" fit --data "$T/data/D15_train.csv" --out "$T/sel.hgp" --select
awk -F, 'NR == 1 || $1 < 4' "$T/data/D15_train.csv" >"$T/four_trials.csv"
refuses 2 "needs at least 6 trials" "$BIN/hgp-train" fit --data "$T/four_trials.csv" --out "$T/sel.hgp" --select \
  --scenario "$T/data/scenario.json"
[ ! -e "$T/sel.hgp" ] || fail "fit --select wrote a model from bad input"
pass "fit --select without a scenario or with too few trials refused"

refuses any "/dev/zero: is a character device" "$BIN/hgp-train" inspect /dev/zero
refuses any "fifo: is a FIFO, not a regular file" "$BIN/hgp-train" inspect "$T/fifo"
pass "inspect /dev/zero and a FIFO refused at once"

# 12 rows of 10^6 state columns.
{ printf 'trial,t'; seq 0 999999 | sed 's/^/,x/' | tr -d '\n'; echo ',u0'
  row=$(yes ,0 | head -n 1000001 | tr -d '\n')
  for t in 0 1 2 3 4 5 6 7 8 9 10 11; do echo "0,$t$row"; done; } >"$T/wide.csv"
refuses any "more than the 194 of trial, t, at most 64 x, 32 u and 96 f columns" \
  "$BIN/hgp-train" fit --data "$T/wide.csv" --out "$T/wide.hgp"
[ ! -e "$T/wide.hgp" ] || fail "a model was written from the wide CSV"
pass "a CSV of 10^6 columns refused on its header"

refuses any "needs an integer in 1..100, got none" "$BIN/hgp-train" baseline mgp --kmax --data "$T/data/D15_train.csv"
pass "--kmax without a value says so"
echo "test_program_files: all passed"
