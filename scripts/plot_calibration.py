#!/usr/bin/python3
"""plot_calibration.py A.json [B.json ...] OUT.png - calibration plot of one or more methods.

Observed against nominal coverage of the central intervals of the predicted mixtures' marginals
(pooled over trials, steps, seeds and state dims), one curve per JSON file, with each method's
1-, 2- and 3-sigma coverage per state dim as points, and the PIT histograms in a second panel.
Each file is the report of `hgp-train eval|baseline --json` or the data file
`--plot-calibration` writes (PATH.png.json); both hold "method" and "calibration".

Runs with Debian's /usr/bin/python3 and its matplotlib (Agg backend, no display). Any failure
prints one line to stderr and exits 1.
"""
import json
import sys


def fail(message):
    sys.stderr.write("plot_calibration.py: %s\n" % message)
    sys.exit(1)


def load(path):
    try:
        with open(path) as f:
            doc = json.load(f)
    except Exception as e:
        fail("%s: %s" % (path, e))
    cal = doc.get("calibration")
    if not isinstance(cal, dict) or "curve" not in cal or "coverage_per_dim" not in cal:
        fail("%s: no calibration block (write it with hgp-train eval|baseline --json)" % path)
    name = doc.get("method", path)
    propagation = (doc.get("details") or {}).get("uann", {}).get("propagation")
    if propagation:  # the two uANN propagations share a method name
        name += " (%s)" % propagation
    return name, cal


def main(argv):
    if len(argv) < 3:
        fail("usage: plot_calibration.py A.json [B.json ...] OUT.png")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception as e:  # a missing matplotlib is the usual reason
        fail("cannot import matplotlib with %s (%s)" % (sys.executable, e))
    methods = [load(p) for p in argv[1:-1]]
    fig, (ax, hx) = plt.subplots(1, 2, figsize=(11, 4.8))
    ax.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--", label="ideal")
    markers = "o^sDv"
    n_bins = int(methods[0][1]["pit_bins"])
    width = 1.0 / (n_bins * len(methods))
    for i, (name, cal) in enumerate(methods):
        nominal, observed = cal["curve"]["nominal"], cal["curve"]["observed"]
        line, = ax.plot(nominal, observed, lw=1.8, label="%s (2-sigma %.1f %%)" % (name, 100 * cal["coverage"][1]))
        for d, _ in enumerate(cal["coverage_per_dim"][0]):
            ax.plot(cal["levels"], [cal["coverage_per_dim"][l][d] for l in range(len(cal["levels"]))],
                    ls="none", marker=markers[d % len(markers)], ms=4, color=line.get_color(), alpha=0.6)
        hist = cal["pit_histogram"]
        hx.bar([(b + (i + 0.5) / len(methods)) / n_bins for b in range(len(hist))], [h * len(hist) for h in hist],
               width=width, color=line.get_color(), label=name)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("nominal coverage of the central interval")
    ax.set_ylabel("observed coverage")
    ax.set_title("coverage (markers: 1/2/3-sigma per state dim)")
    ax.legend(fontsize=8, loc="upper left")
    hx.axhline(1.0, color="0.6", lw=1, ls="--")
    hx.set_xlim(0, 1)
    hx.set_xlabel("PIT F(x_true)")
    hx.set_ylabel("density (1 = uniform)")
    hx.set_title("PIT histogram (pooled over dims)")
    hx.legend(fontsize=8)
    fig.tight_layout()
    try:
        fig.savefig(argv[-1], dpi=110)
    except Exception as e:
        fail("cannot write %s (%s)" % (argv[-1], e))


if __name__ == "__main__":
    main(sys.argv)
