"""hgp_client - ask hgpd for rollouts over LCM from Python.

    from hgp_client import RolloutClient, load_scenario
    client = RolloutClient()                      # hgpd's default URL (ttl=0: this host only)
    reply = client.request(load_scenario("scenario.json"), timeout=2.0)
    reply.mixture_mean()                           # (n_steps x n_x) numpy array

The message classes are the ones lcm-gen writes from lcm_types/*.lcm (package `hgp`).
"""
from .client import DEFAULT_URL, REQUEST_CHANNEL, RolloutClient, RolloutError, RolloutReply, load_scenario

__all__ = ["DEFAULT_URL", "REQUEST_CHANNEL", "RolloutClient", "RolloutError", "RolloutReply", "load_scenario"]
