"""The Python client's reply equals hgp-client's for the same request (same seed): modes,
weights, means and covariances bit for bit; bad input raises, a silent daemon times out.
usage: check_python_client.py SCENARIO.json HGP_CLIENT_REPLY.json URL"""
import json
import sys

import numpy as np

from hgp_client import RolloutClient, load_scenario


def main():
    scenario_path, reference_path, url = sys.argv[1:4]
    scenario = load_scenario(scenario_path)
    client = RolloutClient(url)
    reply = None
    for attempt in range(5):  # the first request after hgpd's start is lost now and then
        try:
            reply = client.request(scenario, timeout=2.0, seed=7)
            break
        except TimeoutError:
            print(f"info: no reply, retry {attempt + 1}")
    if reply is None:
        sys.exit("FAIL: no reply from hgpd")
    with open(reference_path) as f:
        ref = json.load(f)
    components = [c for step in ref["steps"] for c in step["components"]]
    checks = {
        "n_components": np.array_equal(reply.n_components, [len(s["components"]) for s in ref["steps"]]),
        "mode": np.array_equal(reply.mode, [c["mode"] for c in components]),
        "weight": np.array_equal(reply.weight, [c["weight"] for c in components]),
        "mean": np.array_equal(reply.mean, [c["mean"] for c in components]),
        "cov": np.array_equal(reply.cov, [c["cov"] for c in components]),
        "model": reply.model_name == ref["model_name"] and reply.model_checksum == ref["model_checksum"],
    }
    bad = [name for name, ok in checks.items() if not ok]
    if bad:
        sys.exit(f"FAIL: the Python client's reply differs from hgp-client's in {bad}")
    print(f"ok: {reply.n_steps} steps, {len(components)} components equal to hgp-client's bit for bit")
    mean = reply.mixture_mean()
    assert mean.shape == (reply.n_steps, reply.n_x) and np.isfinite(mean).all()
    assert np.allclose(reply.weight.sum(), reply.n_steps)

    bad_scenario = dict(scenario, x0_mean=scenario["x0_mean"][:-1])  # wrong state dimension
    refused = client.request(bad_scenario, timeout=2.0, raise_on_error=False)
    if refused.ok or refused.status_name not in ("bad_request", "model_mismatch"):
        sys.exit(f"FAIL: a request of the wrong dimension got {refused.status_name}")
    print(f"ok: a wrong dimension is refused: {refused.status_name}: {refused.message}")

    silent = RolloutClient(url.replace("7667", "7668"))  # nobody serves there
    try:
        silent.request(scenario, timeout=0.3)
        sys.exit("FAIL: a request nobody serves returned")
    except TimeoutError as e:
        print(f"ok: {e}")


if __name__ == "__main__":
    main()
