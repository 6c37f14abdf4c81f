"""
Do ``"gain"``, ``"positive_gain"`` and ``"hre"`` push the policy the same way? From one fixed policy (it is never
updated here) and one set of fitted human networks, collects many rollouts and, for each, the three human-centred
advantages of the same samples (:func:`sb3_rlhg.gain.human_centred_advantage`) and the on-policy gradient of the human
part, ``g_mode = mean_t grad log pi(a_t|s_t) * w.Â_H,t`` (PPO's surrogate at ratio 1), also after SB3's per-minibatch
normalisation of the combined advantage. Bootstrapping over rollouts gives the cosine and the relative difference of
the mean gradients for N rollouts, and the per-sample variance of each mode. docs/theory.md derives what to expect
(``"gain"`` and ``"hre"`` differ by a state-only baseline) and holds the measured tables:

    .venv/bin/python scripts/measure_gradients.py --game CoinShare --seed 0 --json results/gradients_CoinShare_seed0.json

A control mode, ``"hre_action_shift"``, adds to ``"hre"`` an *action-dependent* shift as large as the gain's baseline
(``|V_H - V_phi - V_omega|`` on samples whose action is 0): it shows what a baseline that is not state-only does.
"""

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import explained_variance
from torch import nn

import wrappers  # noqa: F401  (registers rlhg/Tag-v0)
from sb3_rlhg import RLHG, gain

MODES = ("gain", "positive_gain", "hre", "hre_action_shift")
#: (a, b): compared as cos(g_a, g_b) and ||g_a - g_b|| / ||g_b||
PAIRS = (("gain", "hre"), ("positive_gain", "hre"), ("gain", "positive_gain"), ("hre_action_shift", "hre"))
#: "human": the gradient of w.Â_H alone; "normalized": of the combined advantage A + alpha w.Â_H after SB3's
#: per-minibatch normalisation (the task part is the same in every mode)
KINDS = ("human", "normalized")

#: The measured setups. n_steps * n_envs samples make one rollout (one PPO update's worth).
GAMES: dict[str, dict[str, Any]] = {
    "CoinShare": {
        "env": "rlhg/CoinShare-v0",
        "env_kwargs": {},
        "n_envs": 4,
        "ppo": {"n_steps": 256, "batch_size": 64, "n_epochs": 10},
        "ppo_timesteps": 20_000,
        "stage1_timesteps": 30_720,
        "human_fit_rollouts": 30,
        "rollouts": 256,
    },
    "Tag": {
        "env": "rlhg/Tag-v0",
        "env_kwargs": {"partner": "novice"},
        "n_envs": 4,
        "ppo": {"n_steps": 512, "batch_size": 256, "n_epochs": 4, "ent_coef": 0.01},
        "ppo_timesteps": 50_000,
        "stage1_timesteps": 30_720,
        "human_fit_rollouts": 15,
        "rollouts": 128,
    },
}
#: A small CoinShare setup for the test (tests/algo/test_gradients.py): seconds, not minutes.
FAST_COINSHARE: dict[str, Any] = {
    **GAMES["CoinShare"],
    "n_envs": 2,
    "ppo": {"n_steps": 128, "batch_size": 64, "n_epochs": 4},
    "ppo_timesteps": 2_048,
    "stage1_timesteps": 5_120,
    "human_fit_rollouts": 12,
    "rollouts": 64,
}
#: RLHG settings of the human side (as in zoo_configs/study: V_phi fits poorly at lr 3e-4, docs/findings.md)
HUMAN_KWARGS: dict[str, Any] = {"alpha": 2.0, "human_learning_rate": 1e-3, "primitive_value_epochs": 10}


def fixed_policy_model(setup: dict[str, Any], seed: int) -> RLHG:
    """
    A self-centred PPO trained briefly, as an RLHG model with Stage I done and ``V_H``, ``V_omega`` fitted on rollouts
    of the same, unchanged policy (only the human critics' fit runs, never PPO's ``train``).

    :param setup: one of :data:`GAMES` (or :data:`FAST_COINSHARE`)
    :param seed: seeds PPO, the envs and the human side
    """
    env = make_vec_env(setup["env"], n_envs=setup["n_envs"], seed=seed, env_kwargs=setup["env_kwargs"])
    ppo = PPO("MlpPolicy", env, seed=seed, verbose=0, **setup["ppo"])
    ppo.learn(setup["ppo_timesteps"])
    model = RLHG.from_pretrained(ppo, env, human_advantage="gain", seed=seed, verbose=0, **HUMAN_KWARGS)
    policy_before = _snapshot(model.policy)
    model.estimate_primitive_value(setup["stage1_timesteps"])
    _, callback = model._setup_learn(1, None, True, "gradients", False)  # a fresh reset of the envs, and a logger
    for _ in range(setup["human_fit_rollouts"]):
        model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)  # type: ignore[arg-type]
        # The human critics' own fit of a Stage II update (V_H on G^H, V_omega on the positive gains); V_phi is frozen.
        model._start_human_fit()
        model._finish_human_fit(False)
    check_policy_unchanged(model.policy, policy_before)
    return model


def _snapshot(policy: nn.Module) -> dict[str, th.Tensor]:
    return {name: value.detach().clone() for name, value in policy.state_dict().items()}


def check_policy_unchanged(policy: nn.Module, before: dict[str, th.Tensor]) -> None:
    """Raise if any parameter of ``policy`` differs from the snapshot ``before``: the measurement needs one policy."""
    changed = [name for name, value in policy.state_dict().items() if not th.equal(value, before[name])]
    if changed:
        raise RuntimeError(f"the policy changed during the measurement: {changed}")


class _ActorLogProb(nn.Module):
    """``log pi(a|s)`` of a discrete-action SB3 actor-critic, written so that ``torch.func`` can take per-sample grads."""

    def __init__(self, policy: ActorCriticPolicy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, obs: th.Tensor, action: th.Tensor) -> th.Tensor:
        features = self.policy.extract_features(obs.unsqueeze(0), self.policy.pi_features_extractor)
        logits = self.policy.action_net(self.policy.mlp_extractor.forward_actor(features))[0]
        return th.log_softmax(logits, dim=-1).gather(0, action.reshape(1))[0]


def actor_parameters(policy: ActorCriticPolicy) -> dict[str, th.Tensor]:
    """The parameters ``log pi`` depends on (the actor's; the value head gets no policy gradient), detached."""
    wrapper = _ActorLogProb(policy)
    names = (
        "policy.pi_features_extractor",
        "policy.features_extractor",
        "policy.mlp_extractor.policy_net",
        "policy.action_net",
    )
    return {name: value.detach() for name, value in wrapper.named_parameters() if name.startswith(names)}


def log_prob_jacobian(policy: ActorCriticPolicy, obs: np.ndarray, actions: np.ndarray, chunk: int = 1024) -> th.Tensor:
    """
    Per-sample gradients ``grad_theta log pi(a_t|s_t)``, one row per sample, over :func:`actor_parameters` flattened.

    :param policy: a discrete-action ``ActorCriticPolicy``
    :param obs: ``(n, *obs_shape)``
    :param actions: ``(n,)`` integer actions
    :param chunk: samples per vectorised call (memory)
    :return: ``(n, n_parameters)``
    """
    if not isinstance(policy.action_space, spaces.Discrete):
        raise TypeError(f"the gradient measurement supports Discrete actions, got {policy.action_space}")
    wrapper = _ActorLogProb(policy)
    params = actor_parameters(policy)

    def log_prob(parameters: dict[str, th.Tensor], one_obs: th.Tensor, action: th.Tensor) -> th.Tensor:
        return th.func.functional_call(wrapper, parameters, (one_obs, action))

    per_sample = th.func.vmap(th.func.grad(log_prob), in_dims=(None, 0, 0))
    obs_tensor = th.as_tensor(obs, dtype=th.float32)
    action_tensor = th.as_tensor(actions, dtype=th.long)
    rows = []
    for start in range(0, len(obs_tensor), chunk):
        grads = per_sample(params, obs_tensor[start : start + chunk], action_tensor[start : start + chunk])
        rows.append(th.cat([grads[name].reshape(len(grads[name]), -1) for name in params], dim=1))
    return th.cat(rows)


def human_advantages(model: RLHG) -> dict[str, np.ndarray]:
    """
    ``1(human present) * w.Â_H`` of every sample of the model's rollout buffer (step-major, flat), for each of
    :data:`MODES`, all from the same ``G^H``, ``V_H``, ``V_phi`` and ``V_omega``.
    """
    buffer = model.rollout_buffer
    present = buffer.human_present.reshape(-1)
    weights = model.goal_weights

    def weighted(per_goal: np.ndarray) -> np.ndarray:
        return present * (per_goal * weights).sum(axis=-1).reshape(-1)

    out = {
        mode: weighted(
            gain.human_centred_advantage(mode, buffer.human_returns, buffer.human_values, buffer.gains, buffer.gain_values)
        )
        for mode in gain.HUMAN_ADVANTAGES
    }
    baseline = weighted(buffer.human_values - buffer.primitive_values - buffer.gain_values)
    # The identity docs/theory.md derives: "gain" is "hre" with the state-only baseline V_H - V_phi - V_omega.
    np.testing.assert_allclose(out["gain"] - out["hre"], baseline, rtol=1e-4, atol=1e-4)
    actions = buffer.actions.reshape(-1)
    out["hre_action_shift"] = out["hre"] + np.abs(baseline) * (actions == 0)
    return out


def normalized_by_minibatch(advantages: np.ndarray, batch_size: int, permutation: np.ndarray) -> np.ndarray:
    """SB3's per-minibatch advantage normalisation (``(A - mean) / (std + 1e-8)``, unbiased std) on PPO-like batches."""
    out = np.empty_like(advantages, dtype=np.float64)
    for start in range(0, len(advantages), batch_size):
        idx = permutation[start : start + batch_size]
        batch = advantages[idx].astype(np.float64)
        out[idx] = (batch - batch.mean()) / (batch.std(ddof=1) + 1e-8) if len(batch) > 1 else batch
    return out


@dataclass
class RolloutGradients:
    """Per rollout: the mean gradient of each (kind, mode), and the sums the per-sample variances are pooled from."""

    n_samples: int
    grads: dict[str, dict[str, np.ndarray]]  # kind -> mode -> (n_parameters,)
    squared_norm_sums: dict[str, dict[str, float]]  # kind -> mode -> sum_t ||grad log pi_t * A_t||^2
    advantage_sums: dict[str, tuple[float, float]]  # mode -> (sum Â_H, sum Â_H^2) over the samples
    minibatch_std: dict[str, float]  # mode -> mean per-minibatch std of the combined advantage


def rollout_gradients(model: RLHG, rng: np.random.Generator) -> RolloutGradients:
    """The gradients of the rollout in the model's buffer (filled by ``collect_rollouts``)."""
    buffer = model.rollout_buffer
    human = human_advantages(model)
    n = len(human["hre"])
    obs = buffer.observations.reshape(n, *buffer.obs_shape)
    jacobian = log_prob_jacobian(model.policy, obs, buffer.actions.reshape(-1)).double()
    jacobian_sq = (jacobian**2).sum(dim=1).numpy()
    task = buffer.task_advantages.reshape(-1)
    permutation = rng.permutation(n)  # one minibatch split for every mode, as PPO's shuffle would give all of them
    weights: dict[str, dict[str, np.ndarray]] = {"human": {}, "normalized": {}}
    stds = {}
    for mode, values in human.items():
        combined = task + model.alpha * values  # the human part is already 0 where the human is absent
        weights["human"][mode] = values.astype(np.float64)
        weights["normalized"][mode] = normalized_by_minibatch(combined, model.batch_size, permutation)
        stds[mode] = float(
            np.mean([combined[permutation[s : s + model.batch_size]].std(ddof=1) for s in range(0, n, model.batch_size)])
        )
    grads: dict[str, dict[str, np.ndarray]] = {}
    squared: dict[str, dict[str, float]] = {}
    for kind, per_mode in weights.items():
        stacked = th.as_tensor(np.stack([per_mode[m] for m in MODES], axis=1))  # (n, modes)
        mean_grads = (jacobian.T @ stacked / n).T.numpy()  # (modes, n_parameters)
        grads[kind] = {mode: mean_grads[i] for i, mode in enumerate(MODES)}
        squared[kind] = {mode: float(jacobian_sq @ per_mode[mode] ** 2) for mode in MODES}
    sums = {mode: (float(values.sum()), float((values.astype(np.float64) ** 2).sum())) for mode, values in human.items()}
    return RolloutGradients(n, grads, squared, sums, stds)


@dataclass
class Collected:
    """All measured rollouts, stacked, and a description of the fitted human networks."""

    n_samples_per_rollout: int
    grads: dict[str, dict[str, np.ndarray]]  # kind -> mode -> (n_rollouts, n_parameters)
    squared_norm_sums: dict[str, dict[str, np.ndarray]]  # kind -> mode -> (n_rollouts,)
    advantage_sums: dict[str, np.ndarray]  # mode -> (n_rollouts, 2)
    minibatch_std: dict[str, np.ndarray]  # mode -> (n_rollouts,)
    networks: dict[str, float] = field(default_factory=dict)


def _human_fit_stats(model: RLHG) -> dict[str, np.ndarray]:
    buffer = model.rollout_buffer
    present = buffer.human_present.reshape(-1) > 0
    flat = {
        name: getattr(buffer, name).reshape(-1, model.n_human_goals)[present]
        for name in ("human_returns", "human_values", "primitive_values", "gain_values", "gains")
    }
    probs = _action_probs(model.policy, buffer.observations.reshape(-1, *buffer.obs_shape))
    return {**flat, "max_action_prob": probs.max(axis=1), "entropy": -(probs * np.log(probs + 1e-12)).sum(axis=1)}


def _action_probs(policy: ActorCriticPolicy, obs: np.ndarray) -> np.ndarray:
    with th.no_grad():
        return policy.get_distribution(th.as_tensor(obs, dtype=th.float32)).distribution.probs.numpy()


def collect(model: RLHG, n_rollouts: int, seed: int) -> Collected:
    """
    ``n_rollouts`` rollouts of the fixed policy with the fixed human networks, and their gradients.

    :param model: from :func:`fixed_policy_model`
    :param n_rollouts: rollouts to collect (each ``n_steps * n_envs`` samples)
    :param seed: seeds the minibatch split of the normalised gradients
    """
    before = _snapshot(model.policy)
    human_before = _snapshot(model.human_value)
    rng = np.random.default_rng(seed)
    callback = model._init_callback(None)
    rollouts, fit_stats = [], []
    for _ in range(n_rollouts):
        model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)  # type: ignore[arg-type]
        rollouts.append(rollout_gradients(model, rng))
        fit_stats.append(_human_fit_stats(model))
    check_policy_unchanged(model.policy, before)
    check_policy_unchanged(model.human_value, human_before)
    pooled = {name: np.concatenate([s[name] for s in fit_stats]) for name in fit_stats[0]}
    baseline = pooled["human_values"] - pooled["primitive_values"] - pooled["gain_values"]
    networks = {
        "human_critic_explained_variance": float(
            explained_variance(pooled["human_values"].ravel(), pooled["human_returns"].ravel())
        ),
        "primitive_value_explained_variance": float(
            explained_variance(pooled["primitive_values"].ravel(), pooled["human_returns"].ravel())
        ),
        "gain_mean": float(pooled["gains"].mean()),
        "positive_gain_fraction": float((pooled["gains"] > 0).mean()),
        "gain_value_mean": float(pooled["gain_values"].mean()),
        "baseline_mean": float(baseline.mean()),
        "baseline_rms": float(np.sqrt((baseline**2).mean())),
        "policy_max_action_prob_mean": float(pooled["max_action_prob"].mean()),
        "policy_entropy_mean": float(pooled["entropy"].mean()),
    }
    return Collected(
        n_samples_per_rollout=rollouts[0].n_samples,
        grads={k: {m: np.stack([r.grads[k][m] for r in rollouts]) for m in MODES} for k in KINDS},
        squared_norm_sums={k: {m: np.array([r.squared_norm_sums[k][m] for r in rollouts]) for m in MODES} for k in KINDS},
        advantage_sums={m: np.array([r.advantage_sums[m] for r in rollouts]) for m in MODES},
        minibatch_std={m: np.array([r.minibatch_std[m] for r in rollouts]) for m in MODES},
        networks=networks,
    )


def _draw_weights(n_rollouts: int, n_draw: int, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """
    ``(n_boot, n_rollouts)`` averaging weights. ``n_draw < n_rollouts``: random subsets of ``n_draw`` rollouts without
    replacement (their mean is ``n_draw`` rollouts' worth away from the truth: pool error plus subset error). ``n_draw ==
    n_rollouts``: bootstrap draws with replacement, for a CI of the full estimate.
    """
    if n_draw >= n_rollouts:
        return rng.multinomial(n_rollouts, np.full(n_rollouts, 1.0 / n_rollouts), size=n_boot) / n_rollouts
    weights = np.zeros((n_boot, n_rollouts))
    for row in weights:
        row[rng.choice(n_rollouts, size=n_draw, replace=False)] = 1.0 / n_draw
    return weights


def _interval(values: np.ndarray, estimate: float | None = None) -> dict[str, float]:
    low, median, high = np.percentile(values, [2.5, 50.0, 97.5])
    out = {"median": float(median), "low": float(low), "high": float(high)}
    return out if estimate is None else {"estimate": float(estimate), **out}


def _cosine(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1) + 1e-30)


def _relative_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(a - b, axis=-1) / (np.linalg.norm(b, axis=-1) + 1e-30)


def _norm_ratio(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(a, axis=-1) / (np.linalg.norm(b, axis=-1) + 1e-30)


PAIR_STATISTICS = {"cosine": _cosine, "relative_difference": _relative_difference, "norm_ratio": _norm_ratio}


def compare(collected: Collected, ns: list[int], n_boot: int, seed: int) -> dict[str, Any]:
    """
    For each N, the cosine, relative difference and norm ratio of the N-rollout mean gradients of each pair in
    :data:`PAIRS`: median and 2.5-97.5 % over random subsets of N rollouts (at N = all rollouts: the full estimate and
    its bootstrap CI); and, over all rollouts, each mode's per-sample variances with bootstrap CIs.

    :param collected: from :func:`collect`
    :param ns: the numbers of rollouts N
    :param n_boot: subsets or bootstrap draws per N
    :param seed: seeds the draws
    """
    rng = np.random.default_rng(seed)
    n_rollouts = len(collected.minibatch_std["hre"])
    n_per = collected.n_samples_per_rollout
    pairs: dict[str, Any] = {}
    for kind in KINDS:
        full = {mode: collected.grads[kind][mode].mean(axis=0) for mode in MODES}
        for n_draw in ns:
            weights = _draw_weights(n_rollouts, n_draw, n_boot, rng)
            means = {mode: weights @ collected.grads[kind][mode] for mode in MODES}
            for a, b in PAIRS:
                pairs.setdefault(f"{kind}:{a}_vs_{b}", {})[str(n_draw)] = {
                    name: _interval(
                        statistic(means[a], means[b]), statistic(full[a], full[b]) if n_draw >= n_rollouts else None
                    )
                    for name, statistic in PAIR_STATISTICS.items()
                }
    weights = _draw_weights(n_rollouts, n_rollouts, n_boot, rng)
    variances: dict[str, Any] = {}
    for mode in MODES:
        sums = collected.advantage_sums[mode]
        mean, mean_sq = (weights @ sums[:, 0]) / n_per, (weights @ sums[:, 1]) / n_per
        entry = {"advantage_variance": _interval(mean_sq - mean**2), "advantage_mean": _interval(mean)}
        for kind in KINDS:
            mean_squared_norm = (weights @ collected.squared_norm_sums[kind][mode]) / n_per
            mean_grad = weights @ collected.grads[kind][mode]
            entry[f"{kind}:mean_squared_norm"] = _interval(mean_squared_norm)
            entry[f"{kind}:trace_covariance"] = _interval(mean_squared_norm - (mean_grad**2).sum(-1))
            entry[f"{kind}:mean_gradient_norm"] = _interval(np.linalg.norm(mean_grad, axis=-1))
        entry["minibatch_std_of_combined"] = _interval(weights @ collected.minibatch_std[mode])
        variances[mode] = entry
    return {"pairs": pairs, "variances": variances}


def measure(
    setup: dict[str, Any], seed: int, n_rollouts: int | None = None, ns: list[int] | None = None, n_boot: int = 1000
) -> dict[str, Any]:
    """
    The whole measurement: :func:`fixed_policy_model`, :func:`collect`, :func:`compare`. Returns a JSON-able dict.

    :param setup: one of :data:`GAMES` or :data:`FAST_COINSHARE`
    :param seed: seeds everything
    :param n_rollouts: rollouts to collect (default: the setup's)
    :param ns: numbers of rollouts N to compare at (default: powers of 4 up to ``n_rollouts / 2``, and ``n_rollouts``)
    :param n_boot: subsets or bootstrap draws per N
    """
    th.set_num_threads(1)
    start = time.time()
    n_rollouts = setup["rollouts"] if n_rollouts is None else n_rollouts
    ns = sorted({*(4**k for k in range(1, 10) if 2 * 4**k <= n_rollouts), n_rollouts}) if ns is None else ns
    model = fixed_policy_model(setup, seed)
    setup_seconds = time.time() - start
    collected = collect(model, n_rollouts, seed)
    collect_seconds = time.time() - start - setup_seconds
    result = compare(collected, ns, n_boot, seed)
    n_parameters = collected.grads["human"]["hre"].shape[1]
    return {
        "setup": {**setup, "seed": seed, "n_rollouts": n_rollouts, "ns": ns, "n_boot": n_boot},
        "samples_per_rollout": collected.n_samples_per_rollout,
        "n_actor_parameters": n_parameters,
        "networks": collected.networks,
        **result,
        "seconds": {"setup": setup_seconds, "collect": collect_seconds, "total": time.time() - start},
    }


def _cell(stat: dict[str, float], digits: int = 3) -> str:
    point = stat.get("estimate", stat["median"])
    return f"{point:.{digits}f} [{stat['low']:.{digits}f}, {stat['high']:.{digits}f}]"


def format_tables(result: dict[str, Any]) -> Iterator[str]:
    """Markdown tables of a :func:`measure` result (the form docs/theory.md copies)."""
    setup = result["setup"]
    yield f"{setup['env']} seed {setup['seed']}: {setup['n_rollouts']} rollouts of {result['samples_per_rollout']} samples"
    yield "networks: " + ", ".join(f"{k} {v:.3f}" for k, v in result["networks"].items())
    for kind in KINDS:
        yield ""
        yield (
            f"{kind}: N-rollout mean gradients; N < all: median [2.5 %, 97.5 %] over subsets of N rollouts; "
            "N = all: the estimate [bootstrap 95 % CI]"
        )
        yield "| pair | N | cosine | rel. difference | norm ratio |"
        yield "|---|---|---|---|---|"
        for a, b in PAIRS:
            for n_draw, entry in result["pairs"][f"{kind}:{a}_vs_{b}"].items():
                cells = " | ".join(_cell(entry[name]) for name in PAIR_STATISTICS)
                yield f"| {a} vs {b} | {n_draw} | {cells} |"
    yield ""
    yield "per-sample variances over all rollouts, bootstrap median [95 % CI]; g_t = grad log pi(a_t|s_t) * advantage_t"
    yield "| mode | var(w.Â_H) | human: E‖g_t‖² | human: tr Cov(g_t) | normalized: tr Cov(g_t) | minibatch std(A + α w.Â_H) |"
    yield "|---|---|---|---|---|---|"
    for mode, entry in result["variances"].items():
        cells = [
            _cell(entry["advantage_variance"]),
            _cell(entry["human:mean_squared_norm"], 4),
            _cell(entry["human:trace_covariance"], 4),
            _cell(entry["normalized:trace_covariance"], 4),
            _cell(entry["minibatch_std_of_combined"]),
        ]
        yield f"| {mode} | " + " | ".join(cells) + " |"
