#!/bin/sh
# scripts/plot_plan.py: the simulated cost it prints is the report's cost over the trials'
# rows, computed here by hand for two tiny trials; a PNG and the summary are written; a
# missing CSV is one line and exit 1.
# usage: test_plot_plan.sh PYTHON SCRIPT
set -eu
PYTHON=$1 SCRIPT=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# Cost: (x - (1, 0))' diag(1, 2) (x - (1, 0)) every row, plus 0.5 u^2 on rows t < T = 1.
cat >"$T/report.json" <<'JSON'
{"cost": {"kind": "quadratic", "x_target": [[1, 0]], "x_weight": [[1, 0], [0, 2]], "u_weight": [[0.5]]},
 "policies": [
  {"name": "hand-tuned", "theta": [1, 0], "cost_mean": 10, "cost_sd": 1, "step_cost_mean": [5, 5],
   "mean": [[0, 0], [1, 1]], "var": [[1, 1], [1, 1]]},
  {"name": "planned", "theta": [2, 0], "cost_mean": 4, "cost_sd": 1, "step_cost_mean": [2, 2],
   "mean": [[0, 0], [1, 1]], "var": [[1, 1], [1, 1]]}]}
JSON
# Trial 0: rows (x = (2, 1), u = 2), (x = (1, 0), u = 9): 1 + 2 + 0.5 * 4 + 0 = 5.
# Trial 1: rows (x = (0, 0), u = 0), (x = (3, 1), u = 0): 1 + 0 + 0 + 4 + 2 = 7. Mean 6, s.e. 1.
printf 'trial,t,x0,x1,u0\n0,0,2,1,2\n0,1,1,0,9\n1,0,0,0,0\n1,1,3,1,0\n' >"$T/hand.csv"
# Both trials at the target with u = 0: cost 0.
printf 'trial,t,x0,x1,u0\n0,0,1,0,0\n0,1,1,0,0\n1,0,1,0,0\n1,1,1,0,0\n' >"$T/planned.csv"
"$PYTHON" "$SCRIPT" "$T/report.json" "$T/hand.csv" "$T/planned.csv" "$T/out.png" --summary "$T/s.json" >"$T/out" \
  || fail "plot_plan.py: $(cat "$T/out")"
grep -q '^hand-tuned predicted 10 (sd bound 1), simulated 6 +- 1 over 2 trials$' "$T/out" || fail "hand: $(cat "$T/out")"
grep -q '^planned    predicted 4 (sd bound 1), simulated 0 +- 0 over 2 trials$' "$T/out" || fail "planned: $(cat "$T/out")"
[ -s "$T/out.png" ] && [ -s "$T/s.json" ] || fail "no PNG or summary"
echo "ok: the simulated costs are the report's cost over the rows"
set +e; "$PYTHON" "$SCRIPT" "$T/report.json" "$T/none.csv" "$T/planned.csv" "$T/x.png" >"$T/err" 2>&1; rc=$?; set -e
[ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && grep -q "none.csv" "$T/err" || fail "missing CSV: $rc $(cat "$T/err")"
echo "ok: a missing CSV is one line and exit 1"
