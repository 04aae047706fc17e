#!/usr/bin/python3
"""plot_compare.py DATA.json OUT.png - the paper's Fig. 4b / 6b from `hgp-train compare`.

One panel per chosen state dimension over time: each method's most likely component mean
(a line) and 2-sigma band (shaded), one colour per method, the test trajectories in thin
black. Runs with Debian's /usr/bin/python3 and its matplotlib (Agg backend, no display).
Any failure prints one line to stderr and exits 1.
"""
import json
import sys


def fail(message):
    sys.stderr.write("plot_compare.py: %s\n" % message)
    sys.exit(1)


def main(argv):
    if len(argv) != 3:
        fail("usage: plot_compare.py DATA.json OUT.png")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception as e:  # a missing matplotlib is the usual reason
        fail("cannot import matplotlib with %s (%s)" % (sys.executable, e))
    try:
        with open(argv[1]) as f:
            data = json.load(f)
        dt, dims, methods, test = float(data["dt"]), data["dims"], data["methods"], data["test"]
    except Exception as e:
        fail("%s: %s" % (argv[1], e))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(len(dims), 1, figsize=(8, 2.6 * len(dims)), sharex=True, squeeze=False)
    for row, d in enumerate(dims):
        ax = axes[row][0]
        for trial in test:
            values = trial[row]
            ax.plot([t * dt for t in range(len(values))], values, color="black", lw=0.6, alpha=0.5)
        for k, m in enumerate(methods):
            mean, sd = m["mean"][row], m["std"][row]
            times = [t * dt for t in range(len(mean))]
            colour = colours[k % len(colours)]
            ax.fill_between(times, [a - 2 * s for a, s in zip(mean, sd)], [a + 2 * s for a, s in zip(mean, sd)],
                            color=colour, alpha=0.2, lw=0)
            label = "%s (NLL %.2f, RMSE %.3f)" % (m["label"], m["nll"], m["rmse"]) if row == 0 else None
            ax.plot(times, mean, color=colour, lw=1.5, label=label)
        ax.set_ylabel("x%d" % d)
        ax.grid(alpha=0.3)
    axes[0][0].plot([], [], color="black", lw=0.6, label="test trials")
    axes[0][0].legend(fontsize=8, loc="best")
    axes[0][0].set_title(data.get("title", ""))
    axes[-1][0].set_xlabel("time [s]")
    fig.tight_layout()
    try:
        fig.savefig(argv[2], dpi=110)
    except Exception as e:
        fail("cannot write %s: %s" % (argv[2], e))


if __name__ == "__main__":
    main(sys.argv)
