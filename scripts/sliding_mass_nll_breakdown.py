#!/usr/bin/python3
"""sliding_mass_nll_breakdown.py - where the sliding mass's test NLL goes, against an oracle.

usage: sliding_mass_nll_breakdown.py --work DIR --oracle-trials FIT.csv [options]

Reads the eval JSONs of scripts/sliding_mass_table.sh (DIR/seedS/{D15,D40}_{METHOD}.json, the
predicted mixture of every step in per_step.mixture) and scores test states x_t, t = 1..H,
under each method's mixture with full covariances (the eval's NLL), split by the phase the
test trial is in at step t, read off its states: free (before the halt), stuck (at the
sticky point), slip (moving beyond it; also by steps since the slip) and rest (at rest after
a slip). Next to the methods, an oracle: at every step one Gaussian per hybrid history class
(free, stuck, rest, and slip k steps ago for each k), fitted by maximum likelihood to the
true simulator's trials in FIT.csv, weighted by the classes' frequencies there. It is what a
rollout with an unlimited component budget and the true dynamics would give with one
Gaussian per class; the classes are nearly Gaussian (linear dynamics, Gaussian noise), so it
is close to the best any mixture can do. FIT.csv comes from
  hgp-sim sliding-mass --policy DIR/seed1/scenario.json --trials 20000 --out O --seed 4242
and must not be the scored trials.

options:
  --work DIR            sliding_mass_table.sh's work directory (required)
  --oracle-trials CSV   true trials the oracle is fitted on (required)
  --seeds N             seeds 1..N (default 10)
  --data LIST           comma-separated data sets (default D15,D40)
  --methods LIST        comma-separated JSON names (default ours,budget)
  --trials CSV          score these trials (e.g. fresh hgp-sim --policy trials) instead of
                        each seed's DATA_test.csv
  --reweight N          also each method with its components kept and the weights of every
                        step refitted by EM on the first N oracle trials (the best its
                        components allow; slow)
  --plot OUT.png        per-step mean NLL and the mean NLL by steps since the slip, first
                        data set, every method and the oracle
  --json OUT.json       the table's numbers

Runs with Debian's /usr/bin/python3 (numpy, matplotlib).
"""
import argparse
import json
import math
import sys

import numpy as np

LOG2PI = math.log(2 * math.pi)
PHASES = ("free", "stuck", "slip", "rest")
STICKY_POSITION = 1.0  # sim/src/sliding_mass_params.hpp
POSITION_TOLERANCE = 0.01  # 5 measurement noise standard deviations
VELOCITY_TOLERANCE = 0.03
SLIP_VELOCITY_THRESHOLD = 1.0  # the slip jumps to 5 m/s
SPARSE_CLASS = 10  # oracle classes seen fewer times get a broad covariance
LABELS = {"ours": "hgp, one Gaussian per mode", "budget": "hgp, component budget",
          "oracle": "oracle (one Gaussian per history class)"}


def load_mixture(path):
    with open(path) as f:
        doc = json.load(f)
    steps = []
    for comps in doc["per_step"]["mixture"]:
        steps.append({"w": np.array([c["weight"] for c in comps]),
                      "mean": np.array([c["mean"] for c in comps]),
                      "cov": np.array([c["cov"] for c in comps])})
    return steps


def load_trials(path):
    """trials x (H + 1) x 2 from a CSV with columns trial,t,x0,x1,..."""
    a = np.loadtxt(path, delimiter=",", skiprows=1)
    a = a[np.lexsort((a[:, 1], a[:, 0]))]
    return a[:, 2:4].reshape(len(np.unique(a[:, 0])), -1, 2)


def component_logpdf(x, mean, cov):
    """x: N x 2, mean K x 2, cov K x 2 x 2 -> N x K of log N(x; mean_k, cov_k)."""
    out = np.empty((len(x), len(mean)))
    for k in range(len(mean)):
        L = np.linalg.cholesky(cov[k])
        z = np.linalg.solve(L, (x - mean[k]).T)
        out[:, k] = -0.5 * (z * z).sum(0) - np.log(np.diag(L)).sum() - LOG2PI
    return out


def logsumexp(a):
    m = a.max(1, keepdims=True)
    return (m + np.log(np.exp(a - m).sum(1, keepdims=True)))[:, 0]


def step_nll(steps, X):
    """trials x H of -log p_t(x_t)."""
    H = X.shape[1] - 1
    out = np.empty((len(X), H))
    for t in range(1, H + 1):
        s = steps[t]
        out[:, t - 1] = -logsumexp(component_logpdf(X[:, t], s["mean"], s["cov"]) + np.log(s["w"]))
    return out


def phases(X):
    """Per trial and step the phase index into PHASES, and the steps since the slip (-1 before)."""
    n, steps, _ = X.shape
    phase = np.zeros((n, steps), int)
    since = -np.ones((n, steps), int)
    for i in range(n):
        state, slip_t = 0, -1
        for t in range(steps):
            p, v = X[i, t]
            if state == 0 and abs(p - STICKY_POSITION) < POSITION_TOLERANCE and abs(v) < VELOCITY_TOLERANCE:
                state = 1
            elif state == 1 and v > SLIP_VELOCITY_THRESHOLD:
                state, slip_t = 2, t
            elif state == 2 and abs(v) < VELOCITY_TOLERANCE:
                state = 3
            phase[i, t] = state
            if slip_t >= 0:
                since[i, t] = t - slip_t
    return phase, since


def fit_oracle(F):
    """One Gaussian per hybrid history class and step, fitted to the true trials F."""
    phase, since = phases(F)
    label = phase.copy()  # 0 free, 1 stuck, 3 rest, 4 + k slipped k steps ago
    slipping = phase == 2
    label[slipping] = 4 + since[slipping]
    steps = [None]
    for t in range(1, F.shape[1]):
        w, mean, cov = [], [], []
        for c in np.unique(label[:, t]):
            x = F[label[:, t] == c, t]
            w.append(len(x) / len(F))
            mean.append(x.mean(0))
            cov.append(np.cov(x.T) + 1e-10 * np.eye(2) if len(x) >= SPARSE_CLASS else 1e-2 * np.eye(2))
        steps.append({"w": np.array(w), "mean": np.array(mean), "cov": np.array(cov)})
    return steps


def reweighted(steps, F, iterations=100):
    """The same components, each step's weights refitted by EM on the true trials F."""
    out = [steps[0]]
    for t in range(1, len(steps)):
        s = steps[t]
        log_density = component_logpdf(F[:, t], s["mean"], s["cov"])
        w = s["w"].copy()
        for _ in range(iterations):
            lp = log_density + np.log(np.maximum(w, 1e-300))
            w = np.exp(lp - logsumexp(lp)[:, None]).mean(0)
        out.append(dict(s, w=np.maximum(w, 1e-300)))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split("\n", 2)[2])
    parser.add_argument("--work", required=True)
    parser.add_argument("--oracle-trials", required=True)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--data", default="D15,D40")
    parser.add_argument("--methods", default="ours,budget")
    parser.add_argument("--trials")
    parser.add_argument("--reweight", type=int, default=0)
    parser.add_argument("--plot")
    parser.add_argument("--json")
    args = parser.parse_args()
    F = load_trials(args.oracle_trials)
    oracle = fit_oracle(F)
    fixed = load_trials(args.trials) if args.trials else None
    methods = args.methods.split(",")
    names = methods + ["%s reweighted" % m for m in methods if args.reweight] + ["oracle"]
    report, curves = {}, {}
    for data in args.data.split(","):
        per_seed = {name: [] for name in names}  # [all, free, stuck, slip, rest] per seed
        step_sum = {name: 0 for name in names}
        since_sum, since_count = {name: 0 for name in names}, 0
        shares = []
        for seed in range(1, args.seeds + 1):
            X = fixed if fixed is not None else load_trials("%s/seed%d/%s_test.csv" % (args.work, seed, data))
            phase, since = phases(X)
            phase, since = phase[:, 1:], since[:, 1:]
            shares.append([np.mean(phase == p) for p in range(4)])
            mixtures = {m: load_mixture("%s/seed%d/%s_%s.json" % (args.work, seed, data, m)) for m in methods}
            if args.reweight:
                for m in methods:
                    mixtures["%s reweighted" % m] = reweighted(mixtures[m], F[:args.reweight])
            mixtures["oracle"] = oracle
            slipping = phase == 2
            k_max = 16
            counts = np.array([np.sum(slipping & (since == k)) for k in range(k_max)])
            since_count = since_count + counts
            for name in names:
                nll = step_nll(mixtures[name], X)
                row = [nll.mean()] + [nll[phase == p].mean() if np.any(phase == p) else float("nan") for p in range(4)]
                per_seed[name].append(row)
                step_sum[name] = step_sum[name] + nll.mean(0)
                since_sum[name] = since_sum[name] + np.array(
                    [nll[slipping & (since == k)].sum() for k in range(k_max)])
        share = np.mean(shares, 0)
        print("%s, %d seeds, %s: mean NLL over seeds, all steps and by the test state's phase "
              "(share of steps: %s)" % (data, args.seeds, "trials " + args.trials if args.trials else "each seed's test trials",
                                        ", ".join("%s %.1f %%" % (p, 100 * s) for p, s in zip(PHASES, share))))
        print()
        print("| method | all | " + " | ".join(PHASES) + " |")
        print("|---|---|" + "---|" * 4)
        report[data] = {"phase_share": dict(zip(PHASES, share.tolist()))}
        for name in names:
            mean = np.nanmean(per_seed[name], 0)
            print("| %s | %.2f | %s |" % (name, mean[0], " | ".join("%.2f" % v for v in mean[1:])))
            report[data][name] = {"all": mean[0], **dict(zip(PHASES, mean[1:].tolist())),
                                  "per_seed_all": [r[0] for r in per_seed[name]]}
        print()
        seen = np.where(since_count > 0, since_count, np.nan)
        curves[data] = ({n: step_sum[n] / args.seeds for n in names}, {n: since_sum[n] / seen for n in names})
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        data = args.data.split(",")[0]
        by_step, by_since = curves[data]
        fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.2))
        for name in names:
            label = LABELS.get(name, name)
            left.plot(np.arange(1, len(by_step[name]) + 1), by_step[name], label=label)
            right.plot(np.arange(len(by_since[name])), by_since[name], marker="o", label=label)
        left.set_xlabel("step t")
        left.set_ylabel("mean NLL of x_t (nats)")
        left.set_title("sliding mass %s: per step, mean over trials and %d seeds" % (data, args.seeds))
        right.set_xlabel("steps since the slip (test states in the slip phase)")
        right.set_ylabel("mean NLL (nats)")
        right.set_title("slipping test states")
        for ax in (left, right):
            ax.grid(alpha=0.3)
            ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print("wrote %s" % args.plot)


if __name__ == "__main__":
    try:
        main()
    except (OSError, ValueError, KeyError) as e:
        sys.stderr.write("sliding_mass_nll_breakdown.py: %s\n" % e)
        sys.exit(1)
