#!/usr/bin/env python3
"""Asks hgpd for one rollout of a scenario and prints the mixture's mean and the mode
probabilities per step (hgp_client, LCM's Python module and numpy).
usage: rollout.py SCENARIO.json [--url URL] [--timeout S] [--modes]"""
import argparse
import sys

from hgp_client import DEFAULT_URL, RolloutClient, RolloutError, load_scenario


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--url", default=DEFAULT_URL)
    parser.add_argument("--timeout", type=float, default=2.0)
    parser.add_argument("--modes", action="store_true", help="print the mode probabilities too")
    args = parser.parse_args()
    try:
        scenario = load_scenario(args.scenario)
        reply = RolloutClient(args.url).request(scenario, timeout=args.timeout)
    except (OSError, ValueError, TimeoutError, RolloutError) as e:
        print(f"rollout.py: {e}", file=sys.stderr)
        return 1
    print(f"model {reply.model_name}: {reply.n_steps} steps, {reply.status_name}, "
          f"{reply.compute_us} us compute, {int(reply.n_components.max())} components at most")
    mean = reply.mixture_mean()
    modes = reply.mode_probabilities() if args.modes else None
    for t in range(reply.n_steps):
        line = f"{t:4d} " + " ".join(f"{v:+9.4f}" for v in mean[t])
        if modes is not None:
            line += "  p(mode) " + " ".join(f"{p:.3f}" for p in modes[t])
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
