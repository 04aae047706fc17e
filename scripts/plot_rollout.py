#!/usr/bin/python3
"""plot_rollout.py DATA.json OUT.png - the paper's Fig. 4a from `hgp-train eval|baseline --plot`.

One panel per state dimension over time: each mixture component's mean and 2-sigma band
(several of one mode, with a component budget, each drawn on to the nearest of the next step),
transparency by weight, colour by mode (baselines, which have no modes: one colour), with the
test trajectories overlaid (black) and, for baselines, the particles (thin grey); plus a panel of
the mode weights over time (baselines: the weights of the per-step DPGMM clusters).

Runs with Debian's /usr/bin/python3 and its matplotlib (Agg backend, no display). Any failure
prints one line to stderr and exits 1.
"""
import json
import math
import sys


def fail(message):
    sys.stderr.write("plot_rollout.py: %s\n" % message)
    sys.exit(1)


def main(argv):
    if len(argv) != 3:
        fail("usage: plot_rollout.py DATA.json OUT.png")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.collections import LineCollection, PolyCollection
        from matplotlib.lines import Line2D
    except Exception as e:  # a missing matplotlib is the usual reason
        fail("cannot import matplotlib with %s (%s)" % (sys.executable, e))
    with open(argv[1]) as f:
        data = json.load(f)

    dt = float(data["dt"])
    n_x = int(data["n_x"])
    names = data.get("state_names") or ["x%d" % i for i in range(n_x)]
    mixture = data["mixture"]  # list over steps of list of components
    steps = len(mixture)
    times = [t * dt for t in range(steps)]
    modes = sorted({c["mode"] for step in mixture for c in step})
    palette = plt.get_cmap("tab10")
    colour_of = {m: palette(i % 10) for i, m in enumerate(modes)}

    fig, axes = plt.subplots(n_x + 1, 1, figsize=(9, 2.6 * (n_x + 1)), sharex=True,
                             gridspec_kw={"height_ratios": [3] * n_x + [2]})
    for dim in range(n_x):
        ax = axes[dim]
        for p in data.get("particles", []):
            ax.plot(times[:len(p)], [row[dim] for row in p], color="0.6", lw=0.4, alpha=0.5, zorder=1)
        # Components are not tracked across steps: draw each step-to-step segment of a mode
        # (mixtures with modes) or each component as a dot with an error bar (baselines).
        for m in modes:
            series = []  # (t, mean, sd, weight) of this mode per step, None where absent
            for t, step in enumerate(mixture):
                comp = [c for c in step if c["mode"] == m]
                for c in comp:
                    series.append((t, c["mean"][dim], math.sqrt(max(c["cov"][dim][dim], 0.0)), c["weight"]))
            if m < 0:
                for t, mu, sd, w in series:
                    a = 0.15 + 0.85 * w
                    ax.errorbar(times[t], mu, yerr=2 * sd, fmt="o", ms=2.5, color=colour_of[m],
                                alpha=a, lw=0.8, zorder=3)
                continue
            # Several components of a mode in a step (a component budget): each continues into
            # the next step's component of its mode nearest in mean (over the whole state).
            by_t = {}
            for t, step in enumerate(mixture):
                by_t[t] = [c for c in step if c["mode"] == m]
            lines, line_colours, bands, band_colours = [], [], [], []
            r, g, b, _ = colour_of[m]
            for t in range(steps - 1):
                for c0 in by_t[t]:
                    if not by_t[t + 1]:
                        break
                    c1 = min(by_t[t + 1], key=lambda c: sum((p - q) ** 2 for p, q in zip(c["mean"], c0["mean"])))
                    m0, m1 = c0["mean"][dim], c1["mean"][dim]
                    s0 = math.sqrt(max(c0["cov"][dim][dim], 0.0))
                    s1 = math.sqrt(max(c1["cov"][dim][dim], 0.0))
                    w = 0.5 * (c0["weight"] + c1["weight"])
                    t0, t1 = times[t], times[t + 1]
                    bands.append([(t0, m0 - 2 * s0), (t1, m1 - 2 * s1), (t1, m1 + 2 * s1), (t0, m0 + 2 * s0)])
                    band_colours.append((r, g, b, 0.04 + 0.36 * w))
                    lines.append([(t0, m0), (t1, m1)])
                    line_colours.append((r, g, b, 0.12 + 0.88 * w))
            # One collection per mode: butt caps, so segments do not overlap into dots.
            ax.add_collection(PolyCollection(bands, facecolors=band_colours, edgecolors="none", zorder=2))
            ax.add_collection(LineCollection(lines, colors=line_colours, linewidths=1.8,
                                             capstyle="butt", zorder=3))
        for trial in data["test"]:
            ax.plot(times[:len(trial)], [row[dim] for row in trial], color="k", lw=1.0, ls="--",
                    alpha=0.75, zorder=2.5)  # over the bands, under the means
        ax.autoscale_view()
        ax.set_ylabel(names[dim])
        ax.grid(alpha=0.3)

    ax = axes[n_x]
    if modes and modes[0] >= 0:
        for m in modes:
            w = [sum(c["weight"] for c in step if c["mode"] == m) for step in mixture]
            ax.plot(times, w, color=colour_of[m], lw=1.8, label="mode %d" % m)
        ax.legend(loc="center right", fontsize=8, ncol=2)
        ax.set_ylabel("mode weight")
    else:
        for t, step in enumerate(mixture):
            ws = sorted((c["weight"] for c in step), reverse=True)
            ax.scatter([times[t]] * len(ws), ws, s=8, color=colour_of[modes[0]] if modes else "C0")
        ax.set_ylabel("cluster weights")
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel("time [s]")
    ax.grid(alpha=0.3)

    handles = [Line2D([], [], color="k", ls="--", lw=0.9, label="test trials")]
    if data.get("particles"):
        handles.append(Line2D([], [], color="0.6", lw=0.6, label="particles"))
    handles += [Line2D([], [], color=colour_of[m], lw=1.8,
                       label=("mode %d" % m) if m >= 0 else "DPGMM components") for m in modes]
    axes[0].legend(handles=handles, loc="best", fontsize=8, ncol=2)
    fig.suptitle("%s\n%s" % (data.get("title", ""), data.get("subtitle", "")), fontsize=10)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)


if __name__ == "__main__":
    try:
        main(sys.argv)
    except SystemExit:
        raise
    except Exception as e:
        fail("%s: %s" % (type(e).__name__, e))
