#!/usr/bin/env python3
"""plot_warm_refit.py TABLE.json OUT.png - cold against warm-started refits (warm_refit_study.sh):
fit CPU time and NLL difference against the number of training trials."""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_warm_refit.py TABLE.json OUT.png")
    rows = json.load(open(sys.argv[1]))
    trials = [r["trials"] for r in rows]
    fig, (time_axis, nll_axis) = plt.subplots(1, 2, figsize=(10, 3.6))
    time_axis.plot(trials, [r["cold"]["cpu"] for r in rows], "o-", label="cold fit")
    time_axis.plot(trials, [r["warm"]["cpu"] for r in rows], "s-", label="warm-started fit")
    time_axis.set_xlabel("training trials")
    time_axis.set_ylabel("fit CPU time (s)")
    time_axis.set_ylim(bottom=0)
    time_axis.legend()
    time_axis.grid(alpha=0.3)
    nll_axis.axhline(0, color="grey", lw=0.8)
    nll_axis.plot(trials, [r["warm"]["nll"] - r["cold"]["nll"] for r in rows], "s-", color="C1")
    nll_axis.set_xlabel("training trials")
    nll_axis.set_ylabel("NLL warm - cold (nats)")
    nll_axis.grid(alpha=0.3)
    fig.suptitle("Arm D40 trials arriving in order: refits cold and warm-started")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
