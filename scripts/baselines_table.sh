#!/usr/bin/env bash
# baselines_table.sh [N_SEEDS] - the mGP, uANN (PETS) and ablation rows of the paper's Tables I
# and II.
#
# For every system in SYSTEMS and seeds 1..N (default 10): hgp-sim SYSTEM --seed S (unless the
# seed's data directory already holds the files), then for D15 and D40 the METHODS:
#   mgp           hgp-train baseline mgp                         -> seedS/SET_mgp.json
#   uann          hgp-train baseline uann --propagation ts-inf   -> seedS/SET_uann_ts-inf.json
#                 hgp-train baseline uann --propagation average  -> seedS/SET_uann_average.json
#   switching-gp  hgp-train baseline switching-gp                -> seedS/SET_switching-gp.json
#   no-reset      hgp-train baseline no-reset on the hgp model   -> seedS/SET_no-reset.json
#   ours          hgp-train eval on the same model               -> seedS/SET_ours.json
# each with --seed S (training and prediction seed = data seed) and the programs' defaults
# (docs/BASELINES.md). The hgp model (no-reset, ours) is the data directory's SET.hgp when it
# exists (sliding_mass_table.sh and arm_table.sh leave theirs there), else hgp-train fit
# --seed S with the tables' options (the arm: --kmax 4 --inducing 32) into seedS/SET.hgp; the
# switching GP clusters with the same DPGMM options (--mode-kmax, --inducing). A run whose JSON exists is skipped, so an interrupted table resumes; a
# run that fails leaves SET_METHOD.failed (its last log line) and is retried next time. Times
# are the programs' own (timings.train / train_cpu / predict in the JSON). Prints the Markdown
# tables of docs/BASELINES.md (over seeds, per run, then the covariance floor's effect and the
# calibration: coverage of the 1/2/3-sigma intervals, CRPS) and writes them to table.md and the
# per-run numbers to table.json in the work directory. Exits 1 if a run failed (it is listed in
# the "failed seeds" column), 2 on bad arguments or missing binaries.
#
# Environment:
#   HGP_BIN    directory of hgp-sim and hgp-train (default: build/bin of this repo)
#   WORK_DIR   where results go, WORK_DIR/SYSTEM/seedS/ (default: build/baselines_table)
#   SYSTEMS    "sliding-mass arm" (default) or either one
#   ARM_DATA   directory of the arm's seedS/ data directories (default WORK_DIR/arm; e.g.
#              arm_table.sh's work directory: same files for the same seed)
#   SM_DATA    the same for the sliding mass (default WORK_DIR/sliding-mass)
#   SETS       which datasets (default: "D15 D40")
#   METHODS    which rows (default: "mgp uann switching-gp no-reset ours")
#   FIRST_SEED run seeds FIRST_SEED..N only (default 1; the tables still cover 1..N, e.g. to
#              split a long run over two jobs)
#   MGP_OPTS   extra options of hgp-train baseline mgp  (default: none)
#   UANN_OPTS  extra options of hgp-train baseline uann (default: none)
#   PYTHON3    interpreter for the aggregation (default /usr/bin/python3)
# Time on a lightly loaded 2-core machine: an arm mGP run ~30-60 s, uANN ~5 s (the arm's
# seeds 4-10, 42 runs, took 15.5 min); a sliding-mass run ~10 s CPU (mGP), ~1 s (uANN).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; }
case "${1:-}" in
  -h|--help) usage; exit 0 ;;
esac
seeds="${1:-10}"
[[ $# -le 1 && "$seeds" =~ ^[1-9][0-9]*$ ]] || { usage >&2; exit 2; }
bin="${HGP_BIN:-$repo/build/bin}"
work="${WORK_DIR:-$repo/build/baselines_table}"
systems="${SYSTEMS:-sliding-mass arm}"
sets="${SETS:-D15 D40}"
methods="${METHODS:-mgp uann switching-gp no-reset ours}"
python="${PYTHON3:-/usr/bin/python3}"
for tool in hgp-sim hgp-train; do
  [[ -x "$bin/$tool" ]] || { echo "baselines_table.sh: $bin/$tool not found (build first or set HGP_BIN)" >&2; exit 2; }
done
for system in $systems; do
  [[ "$system" == sliding-mass || "$system" == arm ]] || { echo "baselines_table.sh: unknown system '$system' in SYSTEMS (sliding-mass, arm)" >&2; exit 2; }
done

# Runs one baseline unless its JSON exists: run OUT_PREFIX hgp-train-arguments...
run() {
  local out=$1; shift
  [[ -f "$out.json" ]] && return 0
  echo "  $(basename "$out") ..." >&2
  local start=$SECONDS
  if "$bin/hgp-train" "$@" --json "$out.json.part" >"$out.log" 2>&1; then
    mv "$out.json.part" "$out.json"
    rm -f "$out.failed"
    echo "  $(basename "$out") done ($((SECONDS - start)) s)" >&2
  else
    rm -f "$out.json.part"
    tail -n 1 "$out.log" >"$out.failed"
    echo "  $(basename "$out") FAILED: $(cat "$out.failed") (log: $out.log)" >&2
  fi
}

for system in $systems; do
  if [[ $system == arm ]]; then data_root="${ARM_DATA:-$work/arm}"; else data_root="${SM_DATA:-$work/sliding-mass}"; fi
  for seed in $(seq "${FIRST_SEED:-1}" "$seeds"); do
    data="$data_root/seed$seed"
    dir="$work/$system/seed$seed"
    mkdir -p "$dir"
    [[ -f "$data/scenario.json" && -f "$data/D40_test.csv" ]] || "$bin/hgp-sim" "$system" --out "$data" --seed "$seed" >"$dir/sim.log" 2>&1
    for set in $sets; do
      echo "$system seed $seed $set" >&2
      common=(--data "$data/${set}_train.csv" --test "$data/${set}_test.csv" --scenario "$data/scenario.json" --seed "$seed")
      if [[ $system == arm ]]; then fit_opts=(--kmax 4 --inducing 32); mode_opts=(--mode-kmax 4 --inducing 32)
      else fit_opts=(); mode_opts=(); fi
      has() { [[ " $methods " == *" $1 "* ]]; }
      # shellcheck disable=SC2086
      has mgp && run "$dir/${set}_mgp" baseline mgp "${common[@]}" ${MGP_OPTS:-}
      if has uann; then
        for prop in ts-inf average; do
          # shellcheck disable=SC2086
          run "$dir/${set}_uann_$prop" baseline uann "${common[@]}" --propagation "$prop" ${UANN_OPTS:-}
        done
      fi
      has switching-gp && run "$dir/${set}_switching-gp" baseline switching-gp "${common[@]}" "${mode_opts[@]}"
      if has no-reset || has ours; then
        model="$data/$set.hgp"
        if [[ ! -f $model ]]; then
          model="$dir/$set.hgp"
          [[ -f $model ]] || "$bin/hgp-train" fit --data "$data/${set}_train.csv" --out "$model" --seed "$seed" --quiet \
            "${fit_opts[@]}" >"$dir/${set}_fit.log" 2>&1 || { echo "  fit FAILED (log: $dir/${set}_fit.log)" >&2; continue; }
        fi
        evaluated=(--model "$model" --test "$data/${set}_test.csv" --scenario "$data/scenario.json" --seed "$seed")
        has no-reset && run "$dir/${set}_no-reset" baseline no-reset "${evaluated[@]}"
        has ours && run "$dir/${set}_ours" eval "${evaluated[@]}"
      fi
    done
  done
done

"$python" - "$work" "$seeds" "$systems" "$sets" "$methods" <<'PY' | tee "$work/table.md"
import json, os, statistics as st, sys
work, seeds, systems, sets = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(), sys.argv[4].split()
methods = {"mgp": "mGP", "uann_average": "uANN (average)", "uann_ts-inf": "uANN (TS-∞)",
           "switching-gp": "switching GP", "no-reset": "hgp without reset maps", "ours": "hgp"}
chosen = sys.argv[5].split()
methods = {k: v for k, v in methods.items() if k.split("_")[0] in chosen}
names = {"sliding-mass": "sliding mass", "arm": "arm"}
def spread(v):
    return "%.3g" % v[0] if len(v) == 1 else "%.3g ± %.2g" % (st.mean(v), st.stdev(v))
def med(v, fmt):
    v = [x for x in v if x is not None]
    return fmt % st.median(v) if v else "-"
agg, per, cal_rows, dump = [], [], [], {}
for system in (s for s in names if s in systems):
    for data in sets:
        for method, label in methods.items():
            runs, failed, missing = [], [], []
            for seed in range(1, seeds + 1):
                base = "%s/%s/seed%d/%s_%s" % (work, system, seed, data, method)
                if os.path.exists(base + ".json"):
                    r = json.load(open(base + ".json"))
                    assert r["seeds"] == [seed], base
                    if method.startswith("uann"):
                        assert r["details"]["uann"]["propagation"] == method[5:], base
                    t = r["timings"]
                    floor = r["details"].get("dpgmm", {}).get("covariance_floor")
                    cal = r.get("calibration")
                    runs.append(dict(seed=seed, nll_mean=r["nll_mean"], nll_std=r["nll_std"],
                                     nll_median=r.get("nll_median"),
                                     nll_mean_without_floor=floor["nll_mean_without_floor"] if floor else None,
                                     coverage=cal["coverage"] if cal else None,
                                     crps_mean=cal["crps_mean"] if cal else None,
                                     nll_diag_mean=r["nll_diag_mean"], rmse=r["rmse"],
                                     train_seconds=t.get("train"), train_cpu_seconds=t.get("train_cpu"),
                                     predict_seconds=t["predict"], predict_cpu_seconds=t.get("predict_cpu")))
                elif os.path.exists(base + ".failed"):
                    failed.append("%d (%s)" % (seed, open(base + ".failed").read().strip()))
                else:
                    missing.append(str(seed))
            dump.setdefault(system, {}).setdefault(data, {})[method] = dict(runs=runs, failed=failed, missing=missing)
            note = "; ".join(failed + (["not run: " + " ".join(missing)] if missing else [])) or "-"
            if not runs:
                agg.append("| %s | %s | %s | 0 | - | - | - | - | - | - | - | %s |" % (names[system], data, label, note))
                continue
            nll = [x["nll_mean"] for x in runs]
            cpu = [x["train_cpu_seconds"] for x in runs if x["train_cpu_seconds"] is not None]
            agg.append("| %s | %s | %s | %d | %s | %.3g | %.3g | %s | %s | %s | %s | %s |" % (
                names[system], data, label, len(runs), spread(nll), st.median(nll),
                st.mean([x["nll_std"] for x in runs]), spread([x["rmse"] for x in runs]),
                med([x["train_seconds"] for x in runs], "%.1f"), med(cpu, "%.1f"),
                med([x["predict_seconds"] for x in runs], "%.2f"), note))
            if all(x["coverage"] is not None for x in runs):
                unfloored = [x["nll_mean_without_floor"] for x in runs if x["nll_mean_without_floor"] is not None]
                cal_rows.append("| %s | %s | %s | %d | %s | %s | %s | %s | %s | %s | %s |" % (
                    names[system], data, label, len(runs), spread(nll), "%.3g" % st.median(nll),
                    spread(unfloored) if unfloored else "-", "%.3g" % st.median(unfloored) if unfloored else "-",
                    " / ".join("%.1f" % (100 * st.mean([x["coverage"][l] for x in runs])) for l in range(3)),
                    spread([100 * x["coverage"][1] for x in runs]), spread([x["crps_mean"] for x in runs])))
            for x in runs:
                c = x["train_cpu_seconds"]
                per.append("| %s | %s | %s | %d | %.3f ± %.3f | %.3f | %.4f | %.1f / %s | %.2f |" % (
                    names[system], data, label, x["seed"], x["nll_mean"], x["nll_std"], x["nll_diag_mean"],
                    x["rmse"], x["train_seconds"] or 0.0, "-" if c is None else "%.1f" % c, x["predict_seconds"]))
print("| system | data | method | seeds | NLL mean ± spread over seeds | NLL median over seeds | within-run NLL std (mean) | RMSE ± spread | train s wall (median) | train s CPU (median) | predict s wall (median) | failed seeds |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
print("\n".join(agg))
print()
print("| system | data | method | seed | NLL mean ± std (steps, trials) | NLL diag | RMSE | train s (wall / CPU) | predict s (wall) |")
print("|---|---|---|---|---|---|---|---|---|")
print("\n".join(per))
if cal_rows:
    print()
    print("| system | data | method | seeds | NLL mean ± spread (floored) | NLL median over seeds | NLL mean without the floor | its median | coverage 1 / 2 / 3 sigma % (mean over seeds) | 2-sigma coverage % ± spread | CRPS ± spread |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(cal_rows))
json.dump(dump, open("%s/table.json" % work, "w"), indent=1)
sys.exit(1 if any(m["failed"] for d in dump.values() for s in d.values() for m in s.values()) else 0)
PY
