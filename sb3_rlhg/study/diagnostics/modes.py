"""
Do the human-advantage modes learn differently? On CoinShare, from one pi_0 (PPO), each mode (``gain``,
``positive_gain``, ``hre``) continues with the same seed and steps; after every block of steps the exact action
probabilities at all states give P(LEAVE | the human can reach the coin) and P(HELP | it cannot). The measurement
behind the behavioural test in tests/algo/test_stages.py (docs/findings.md):

    .venv/bin/python scripts/diagnose_modes.py --seeds 0 1 2 --json results/modes_CoinShare.json
"""

import argparse
import json
import pathlib

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import RLHG, CoinShareEnv
from sb3_rlhg.envs import HELP, LEAVE
from sb3_rlhg.files import write_json_atomic

HYPERPARAMETERS = {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": 1e-3}


def _leave_and_help(model, obs: np.ndarray, reachable: np.ndarray) -> list[float]:
    with th.no_grad():
        probs = model.policy.get_distribution(th.as_tensor(obs)).distribution.probs.numpy()
    return [round(float(probs[reachable, LEAVE].mean()), 3), round(float(probs[~reachable, HELP].mean()), 3)]


def curves(seed: int, pretrain_steps: int, block: int, blocks: int, alpha: float) -> dict:
    """Per mode, ``[P(LEAVE | reachable), P(HELP | unreachable)]`` after each block, and pi_0's."""
    pretrained = PPO("MlpPolicy", make_vec_env(CoinShareEnv, n_envs=4, seed=seed), seed=seed, **HYPERPARAMETERS)
    pretrained.learn(pretrain_steps)
    obs, _ = CoinShareEnv().human_values(lambda o: np.full((len(o), 3), 1 / 3), 0.99)
    reachable = obs[:, 1] == 1.0
    record: dict = {"seed": seed, "pi_0": _leave_and_help(pretrained, obs, reachable)}
    for mode in ("gain", "positive_gain", "hre"):
        env = make_vec_env(CoinShareEnv, n_envs=4, seed=seed)
        model = RLHG.from_pretrained(
            pretrained, env, seed=seed, alpha=alpha, human_advantage=mode, primitive_value_timesteps=10_000
        )
        record[mode] = []
        for index in range(blocks):
            model.learn(block, reset_num_timesteps=index == 0)
            record[mode].append(_leave_and_help(model, obs, reachable))
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--pretrain-steps", type=int, default=40_000)
    parser.add_argument("--block", type=int, default=10_000)
    parser.add_argument("--blocks", type=int, default=6)
    parser.add_argument("--alpha", type=float, default=2.0)
    parser.add_argument("--json", type=pathlib.Path, default=None)
    args = parser.parse_args()
    th.set_num_threads(1)
    records = []
    for seed in args.seeds:
        records.append(curves(seed, args.pretrain_steps, args.block, args.blocks, args.alpha))
        print(json.dumps(records[-1]), flush=True)
    if args.json is not None:
        write_json_atomic(args.json, {"settings": vars(args) | {"json": str(args.json)}, "seeds": records})
