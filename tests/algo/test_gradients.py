"""
The gradient measurement (sb3_rlhg.study.diagnostics.gradients, docs/theory.md): its pieces against plain autograd, and
its fast CoinShare version against what the theory says: "gain" and "hre" have the same expected policy gradient (they
differ by a state-only baseline), "positive_gain" does not, and an action-dependent shift of the same size would not.
"""

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

from sb3_rlhg import CoinShareEnv
from sb3_rlhg.study.diagnostics import gradients


def test_per_sample_gradients_match_autograd():
    model = PPO("MlpPolicy", CoinShareEnv(), n_steps=64, seed=0)
    rng = np.random.default_rng(0)
    obs = rng.random((50, 2)).astype(np.float32)
    actions = rng.integers(0, 3, size=50)
    weights = th.as_tensor(rng.normal(size=50))

    jacobian = gradients.log_prob_jacobian(model.policy, obs, actions, chunk=16)

    model.policy.zero_grad()
    _, log_prob, _ = model.policy.evaluate_actions(th.as_tensor(obs), th.as_tensor(actions))
    (log_prob.double() * weights).sum().backward()
    names = gradients.actor_parameters(model.policy)
    by_name = dict(model.policy.named_parameters())
    expected = th.cat([by_name[name.removeprefix("policy.")].grad.reshape(-1) for name in names])
    assert jacobian.shape == (50, expected.numel())
    th.testing.assert_close(jacobian.double().T @ weights, expected.double(), rtol=1e-4, atol=1e-5)
    # the value head is not among the parameters: log pi does not depend on it
    assert not any("value_net" in name for name in names)


def test_minibatch_normalisation_is_sb3s():
    rng = np.random.default_rng(1)
    advantages = rng.normal(3.0, 2.0, size=10).astype(np.float32)
    permutation = rng.permutation(10)
    out = gradients.normalized_by_minibatch(advantages, 4, permutation)
    for start in (0, 4, 8):
        idx = permutation[start : start + 4]
        batch = th.as_tensor(advantages[idx], dtype=th.float64)
        np.testing.assert_allclose(out[idx], ((batch - batch.mean()) / (batch.std() + 1e-8)).numpy(), rtol=1e-6)


# Thresholds from the fast measurement below (FAST_COINSHARE: 64 rollouts of 256 samples) over seeds 0-7, on
# 2026-12-15 (table in docs/theory.md, "The test's thresholds"): cos(gain, hre) 0.998-0.9999 (seed 0, the one tested:
# 0.998); rel. difference gain vs hre 0.017-0.066 (seed 0: 0.066); positive_gain vs hre 0.69-0.83; hre_action_shift vs
# hre 1.21-2.16; the 4-rollout means' difference over the full one ("shrink"): gain 2.1-8.8, positive_gain 1.00-1.01.
# Pure noise would shrink by sqrt(16) = 4, a bias by 1.
@pytest.mark.trains
def test_gain_and_hre_share_the_expected_gradient_positive_gain_does_not():
    th.set_num_threads(1)
    setup = gradients.FAST_COINSHARE
    model = gradients.fixed_policy_model(setup, seed=0)
    collected = gradients.collect(model, setup["rollouts"], seed=0)
    grads = {mode: collected.grads["human"][mode] for mode in gradients.MODES}  # (n_rollouts, n_parameters)
    full = {mode: g.mean(axis=0) for mode, g in grads.items()}

    def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.linalg.norm(a - b) / np.linalg.norm(b))

    cosine = float(full["gain"] @ full["hre"] / (np.linalg.norm(full["gain"]) * np.linalg.norm(full["hre"])))
    gain_difference = relative_difference(full["gain"], full["hre"])
    positive_difference = relative_difference(full["positive_gain"], full["hre"])
    assert cosine > 0.99
    assert gain_difference < 0.15
    assert positive_difference > 0.35
    assert positive_difference > 3 * gain_difference
    # The check can fail: "hre" with an action-dependent shift as large as the gain's baseline is far off.
    assert relative_difference(full["hre_action_shift"], full["hre"]) > 0.6

    # gain vs hre is noise, so it shrinks with more rollouts; positive_gain's is a bias, so it does not.
    def shrink(mode: str) -> float:
        starts = range(0, len(grads[mode]), 4)
        groups = [relative_difference(grads[mode][i : i + 4].mean(0), grads["hre"][i : i + 4].mean(0)) for i in starts]
        return float(np.mean(groups)) / relative_difference(full[mode], full["hre"])

    assert shrink("gain") > 1.5
    assert shrink("positive_gain") < 1.15
