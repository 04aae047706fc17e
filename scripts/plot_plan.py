#!/usr/bin/python3
"""plot_plan.py REPORT.json HAND.csv PLANNED.csv OUT.png [options] - predicted against
simulated outcome of hgp-plan's policies.

REPORT.json is `hgp-plan --report`: the cost it minimised and, for the hand-tuned and the
planned policy, hgpd's expected cost per step and its predicted mixture mean and variance per
step. HAND.csv and PLANNED.csv are `hgp-sim ... --policy FILE --trials N` of the same two
policies. The script computes each simulated trial's cost with the report's cost (the same
formula hgpd evaluates in closed form), prints predicted and simulated totals, and draws:
  left:   expected cost per step, predicted (lines) and simulated mean (dots), both policies;
  middle: state --state's mean and 2-sigma band, predicted against the simulated trials';
  right:  with --reference (hgp-sim arm's reference.csv) the peg tip's distance from the
          reference in the simulated trials (the CSV's f0..f2), mean and 90 % band.
--summary FILE writes the printed figures as JSON. Runs with Debian's /usr/bin/python3 and its
matplotlib and numpy (Agg backend). Any failure prints one line to stderr and exits 1.
"""
import argparse
import csv
import json
import math
import sys


def fail(message):
    sys.stderr.write("plot_plan.py: %s\n" % message)
    sys.exit(1)


try:
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:
    fail("needs numpy and matplotlib (%s)" % e)


def read_trials(path):
    """{trial id: (X, U, F)} with rows in t order."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    if len(rows) < 2:
        fail("%s: no trials" % path)
    header = rows[0]
    cols = {prefix: [i for i, h in enumerate(header) if h.startswith(prefix) and h[len(prefix):].isdigit()]
            for prefix in ("x", "u", "f")}
    trials = {}
    for row in rows[1:]:
        trials.setdefault(row[0], []).append(row)
    out = []
    for rows_ in trials.values():
        rows_.sort(key=lambda r: int(r[1]))
        values = np.array([[float(v) for v in r] for r in rows_])
        out.append((values[:, cols["x"]], values[:, cols["u"]], values[:, cols["f"]]))
    return out


def step_costs(cost, X, U):
    """Per-step cost of one trial: the report's cost at every row, the action term t < T."""
    targets = np.array(cost["x_target"])
    W = np.array(cost["x_weight"])
    T = X.shape[0] - 1
    d = X - (targets if len(targets) > 1 else targets[0])
    state = np.einsum("ti,ij,tj->t", d, W, d)
    if cost["kind"] == "saturating":
        return 1.0 - np.exp(-0.5 * state)
    c = state.copy()
    if "u_weight" in cost:
        R = np.array(cost["u_weight"])
        c[:T] += np.einsum("ti,ij,tj->t", U[:T], R, U[:T])
    return c


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("report")
    ap.add_argument("hand")
    ap.add_argument("planned")
    ap.add_argument("out")
    ap.add_argument("--state", type=int, default=0)
    ap.add_argument("--state-name", default=None)
    ap.add_argument("--reference", default=None)
    ap.add_argument("--title", default="")
    ap.add_argument("--dt", type=float, default=0.05)
    ap.add_argument("--summary", default=None)
    a = ap.parse_args()
    try:
        with open(a.report) as f:
            report = json.load(f)
    except (OSError, ValueError) as e:
        fail("%s: %s" % (a.report, e))
    cost = report["cost"]
    policies = report["policies"]
    sims = [read_trials(a.hand), read_trials(a.planned)]
    n_x = len(policies[0]["mean"][0])
    if not 0 <= a.state < n_x:
        fail("--state must be 0..%d" % (n_x - 1))
    reference = None
    if a.reference:
        try:
            with open(a.reference, newline="") as f:
                rows = list(csv.reader(f))
            reference = np.array([[float(v) for v in r[1:4]] for r in rows[1:]])
        except (OSError, ValueError, IndexError) as e:
            fail("%s: %s" % (a.reference, e))

    panels = 3 if reference is not None else 2
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.2))
    colours = ["tab:blue", "tab:red"]
    summary = {"policies": []}
    for p, trials, colour in zip(policies, sims, colours):
        per_step = np.array([step_costs(cost, X, U) for X, U, _ in trials])
        totals = per_step.sum(axis=1)
        n = len(totals)
        sim_mean, sim_se = float(totals.mean()), float(totals.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0
        entry = {"name": p["name"], "theta": p["theta"], "predicted_cost": p["cost_mean"],
                 "predicted_cost_sd_bound": p["cost_sd"], "simulated_cost": sim_mean, "simulated_cost_se": sim_se,
                 "trials": n}
        t = np.arange(per_step.shape[1]) * a.dt
        ax = axes[0]
        ax.plot(t, p["step_cost_mean"], color=colour, label="%s predicted (%.4g)" % (p["name"], p["cost_mean"]))
        ax.plot(t, per_step.mean(axis=0), ".", color=colour, ms=3,
                label="%s simulated (%.4g +- %.2g)" % (p["name"], sim_mean, sim_se))
        ax = axes[1]
        mean = np.array(p["mean"])[:, a.state]
        sd = np.sqrt(np.maximum(np.array(p["var"])[:, a.state], 0.0))
        ax.plot(t, mean, color=colour, label="%s predicted" % p["name"])
        ax.fill_between(t, mean - 2 * sd, mean + 2 * sd, color=colour, alpha=0.15)
        xs = np.array([X[:, a.state] for X, _, _ in trials])
        ax.plot(t, xs.mean(axis=0), "--", color=colour, label="%s simulated" % p["name"])
        ax.plot(t, xs.mean(axis=0) - 2 * xs.std(axis=0), ":", color=colour, lw=0.8)
        ax.plot(t, xs.mean(axis=0) + 2 * xs.std(axis=0), ":", color=colour, lw=0.8)
        if reference is not None:
            errors = np.array([np.linalg.norm(F[:, 0:3] - reference, axis=1) for _, _, F in trials]) * 100.0
            entry["simulated_tip_error_cm_mean"] = float(errors.mean())
            entry["simulated_tip_error_cm_final"] = float(errors[:, -1].mean())
            ax = axes[2]
            ax.plot(t, errors.mean(axis=0), color=colour, label="%s (mean %.2f cm)" % (p["name"], errors.mean()))
            ax.fill_between(t, np.percentile(errors, 5, axis=0), np.percentile(errors, 95, axis=0), color=colour,
                            alpha=0.15)
        summary["policies"].append(entry)
        print("%-10s predicted %.4g (sd bound %.3g), simulated %.4g +- %.2g over %d trials%s" % (
            p["name"], p["cost_mean"], p["cost_sd"], sim_mean, sim_se, n,
            "; simulated tip error %.3f cm mean, %.3f cm at the end" % (
                entry["simulated_tip_error_cm_mean"], entry["simulated_tip_error_cm_final"])
            if reference is not None else ""))
    axes[0].set_title("expected cost per step")
    axes[0].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    axes[1].set_title("%s: predicted mean +- 2 sd vs simulated" % (a.state_name or "x%d" % a.state))
    axes[1].set_xlabel("t [s]")
    axes[1].legend(fontsize=7)
    if reference is not None:
        axes[2].set_title("simulated peg-tip distance from the reference [cm]")
        axes[2].set_xlabel("t [s]")
        axes[2].legend(fontsize=7)
    if a.title:
        fig.suptitle(a.title, fontsize=10)
    fig.tight_layout()
    try:
        fig.savefig(a.out, dpi=110, format="png")
        if a.summary:
            with open(a.summary, "w") as f:
                json.dump(summary, f, indent=1)
    except OSError as e:
        fail("%s: %s" % (a.out, e.strerror))


if __name__ == "__main__":
    main()
