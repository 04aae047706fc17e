"""RolloutClient: one request at a time to hgpd, replies as numpy arrays."""
import json
import os
import time

import lcm
import numpy as np

from hgp import rollout_request_t, rollout_response_t

DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"  # hgpd's default
REQUEST_CHANNEL = "HGP_ROLLOUT_REQUEST"
STATUS_NAMES = {0: "ok", 1: "degraded", 2: "deadline_truncated", 3: "bad_request", 4: "model_mismatch",
                5: "overloaded", 6: "internal_error"}


class RolloutError(RuntimeError):
    """hgpd refused or failed the request (status and message from the reply)."""


def load_scenario(path):
    """Reads a scenario JSON file (the format hgp-client and hgp-train use) into a dict of
    numpy arrays; raises ValueError naming the field when it does not fit."""
    with open(path) as f:
        doc = json.load(f)
    for key in ("x0_mean", "x0_cov", "horizon", "policy"):
        if key not in doc:
            raise ValueError(f"{path}: missing '{key}'")
    policy = doc["policy"]
    for key in ("K", "k", "S"):
        if key not in policy:
            raise ValueError(f"{path}: missing 'policy.{key}'")
    s = {"x0_mean": np.asarray(doc["x0_mean"], dtype=float), "x0_cov": np.asarray(doc["x0_cov"], dtype=float),
         "horizon": int(doc["horizon"])}
    n_x = s["x0_mean"].shape[0]
    if s["x0_cov"].shape != (n_x, n_x):
        raise ValueError(f"{path}: x0_cov must be {n_x} x {n_x}")
    K, k, S = (np.asarray(policy[key], dtype=float) for key in ("K", "k", "S"))
    # One value for every step, or one per step (as the C++ reader accepts): make all per step.
    K = K[None] if K.ndim == 2 else K
    k = k[None] if k.ndim == 1 else k
    S = S[None] if S.ndim == 2 else S
    steps = max(K.shape[0], k.shape[0], S.shape[0])
    K, k, S = (np.repeat(a, steps, axis=0) if a.shape[0] == 1 else a for a in (K, k, S))
    if not (K.shape[0] == k.shape[0] == S.shape[0]):
        raise ValueError(f"{path}: policy.K, k and S list different numbers of steps")
    n_u = k.shape[1]
    if K.shape[1:] != (n_u, n_x) or S.shape[1:] != (n_u, n_u):
        raise ValueError(f"{path}: policy shapes do not fit n_x {n_x}, n_u {n_u}")
    if steps != 1 and steps < s["horizon"]:
        raise ValueError(f"{path}: policy has {steps} steps, fewer than horizon {s['horizon']}")
    s.update(K=K, k=k, S=S)
    for bound in ("u_min", "u_max"):
        if bound in policy:
            s[bound] = np.asarray(policy[bound], dtype=float)
    return s


class RolloutReply:
    """A decoded hgp.rollout_response_t. Arrays are numpy: n_components (n_steps),
    mode / weight (n_total), mean (n_total x n_x), cov (n_total x n_x x n_x)."""

    def __init__(self, msg):
        self.request_id, self.sequence = msg.request_id, msg.sequence
        self.status, self.message = msg.status, msg.message
        self.status_name = STATUS_NAMES.get(msg.status, str(msg.status))
        self.model_name, self.model_checksum = msg.model_name, msg.model_checksum
        self.queue_us, self.compute_us = msg.queue_us, msg.compute_us
        self.mc_samples, self.max_components = msg.mc_samples, msg.max_components
        self.mass_pruned, self.mass_not_in_table = msg.mass_pruned, msg.mass_not_in_table
        n_x, total = msg.n_x, msg.n_total
        self.n_x, self.n_steps = n_x, msg.n_steps
        self.n_components = np.asarray(msg.n_components, dtype=np.int32)
        self.mode = np.asarray(msg.mode, dtype=np.int32)
        self.weight = np.asarray(msg.weight, dtype=float)
        self.mean = np.asarray(msg.mean, dtype=float).reshape(total, n_x)
        self.cov = np.zeros((total, n_x, n_x))
        rows, cols = np.triu_indices(n_x)  # the reply carries each covariance's upper triangle, row by row
        packed = np.asarray(msg.cov, dtype=float).reshape(total, -1) if total else np.zeros((0, len(rows)))
        self.cov[:, rows, cols] = packed
        self.cov[:, cols, rows] = packed
        self.offsets = np.concatenate([[0], np.cumsum(self.n_components)])

    @property
    def ok(self):
        return self.status in (0, 1, 2)  # served, possibly degraded or truncated

    def step(self, t):
        """(mode, weight, mean, cov) of step t's components."""
        a, b = self.offsets[t], self.offsets[t + 1]
        return self.mode[a:b], self.weight[a:b], self.mean[a:b], self.cov[a:b]

    def mixture_mean(self):
        """(n_steps x n_x): the mixture's mean per step."""
        return np.stack([w @ m for _, w, m, _ in (self.step(t) for t in range(self.n_steps))])

    def mode_probabilities(self, n_modes=None):
        """(n_steps x n_modes): each mode's weight per step (n_modes: the model's, default the
        highest mode seen + 1)."""
        seen = int(self.mode.max()) + 1 if self.mode.size else 0
        n_modes = seen if n_modes is None else n_modes
        if n_modes < seen:
            raise ValueError(f"the reply has mode {seen - 1}, more than n_modes {n_modes}")
        p = np.zeros((self.n_steps, n_modes))
        for t in range(self.n_steps):
            modes, w, _, _ = self.step(t)
            np.add.at(p[t], modes, w)
        return p


class RolloutClient:
    """Sends hgp.rollout_request_t on REQUEST_CHANNEL and waits for the reply with its id on a
    reply channel of its own."""

    def __init__(self, url=DEFAULT_URL, reply_channel=None):
        self._lcm = lcm.LCM(url)
        self._reply_channel = reply_channel or f"HGP_PY_REPLY_{os.getpid()}_{id(self) & 0xffff:x}"
        self._replies = {}
        self._subscription = self._lcm.subscribe(self._reply_channel, self._on_reply)
        self._next_id = int(time.time() * 1000) & 0x7fffffff

    def _on_reply(self, channel, data):
        try:
            msg = rollout_response_t.decode(data)
        except ValueError:
            return  # not a reply (wrong fingerprint): ignore
        self._replies[msg.request_id] = msg

    def request(self, scenario, timeout=1.0, horizon=None, initial_mode=-1, mc_samples=0, max_components=0,
                deadline_ms=0, seed=1, raise_on_error=True):
        """One rollout of `scenario` (load_scenario's dict). Returns a RolloutReply; raises
        TimeoutError when no reply came within `timeout` seconds and RolloutError when hgpd
        refused or failed the request (unless raise_on_error is False)."""
        r = rollout_request_t()
        self._next_id += 1
        r.request_id = self._next_id
        r.utime = int(time.time() * 1e6)
        r.reply_channel = self._reply_channel
        x0_mean, x0_cov = scenario["x0_mean"], scenario["x0_cov"]
        r.n_x = int(x0_mean.shape[0])
        r.n_u = int(scenario["k"].shape[1])
        r.horizon = int(horizon or scenario["horizon"])
        r.x0_mean = [float(v) for v in x0_mean]
        r.x0_cov = x0_cov.tolist()
        r.initial_mode = int(initial_mode)
        steps = scenario["k"].shape[0]
        r.policy_steps = 1 if steps == 1 else min(steps, r.horizon)  # entries past the horizon are unused
        r.K = scenario["K"][:r.policy_steps].tolist()
        r.k = scenario["k"][:r.policy_steps].tolist()
        r.S = scenario["S"][:r.policy_steps].tolist()
        bounded = "u_min" in scenario or "u_max" in scenario
        r.n_u_bounds = r.n_u if bounded else 0
        r.u_min = list(scenario.get("u_min", [-1e100] * r.n_u)) if bounded else []
        r.u_max = list(scenario.get("u_max", [1e100] * r.n_u)) if bounded else []
        r.mc_samples, r.max_components = int(mc_samples), int(max_components)
        r.deadline_us = int(deadline_ms * 1000)
        r.seed = int(seed)
        r.ut_alpha = r.ut_beta = r.ut_kappa = 0.0
        self._lcm.publish(REQUEST_CHANNEL, r.encode())
        end = time.monotonic() + timeout
        while r.request_id not in self._replies:
            left = end - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no reply from hgpd within {timeout} s (request {r.request_id})")
            self._lcm.handle_timeout(max(1, int(left * 1000)))
        reply = RolloutReply(self._replies.pop(r.request_id))
        if raise_on_error and not reply.ok:
            raise RolloutError(f"hgpd: {reply.status_name}: {reply.message}")
        return reply

    def close(self):
        self._lcm.unsubscribe(self._subscription)
