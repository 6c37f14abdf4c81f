"""
Steps per second of stock PPO and of RLHG Stage II with identical settings on the same env,
interleaved in one run (short blocks in rotating order), one torch thread. A second, identical
PPO runs beside them as a noise floor: its ratio to the first shows how much of any difference is
the machine (these VMs vary by +-20 % from block to block).

    .venv/bin/python scripts/bench_throughput.py                      # CoinShare (the env costs ~nothing: worst case)
    .venv/bin/python scripts/bench_throughput.py --env rlhg/KAZ-v0 --import wrappers  # any id with info["human_reward"]
    .venv/bin/python scripts/bench_throughput.py --recurrent --env rlhg/TagFlicker-v0 --import wrappers
                                                      # RecurrentRLHG against RecurrentPPO (LSTM policies)
    .venv/bin/python scripts/bench_throughput.py --breakdown          # where RLHG's extra time goes, per part

The last line is ``rlhg/ppo steps-per-second ratio: X.XX`` (median over rounds of the per-round ratios).
"""

from __future__ import annotations

import argparse
import importlib
import json
import pathlib
import statistics
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch as th
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import sb3_rlhg  # noqa: F401  (registers rlhg/CoinShare-v0)
from sb3_rlhg import RLHG, RecurrentRLHG
from sb3_rlhg.files import atomic_open


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="rlhg/CoinShare-v0", help="gymnasium id")
    parser.add_argument("--import", dest="imports", nargs="*", default=[], help="modules that register the id (e.g. wrappers)")
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument("--n-steps", type=int, default=512)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--n-epochs", type=int, default=4)
    parser.add_argument("--block", type=int, default=None, help="timesteps per timed block (default: 2 rollouts)")
    parser.add_argument("--rounds", type=int, default=24)
    parser.add_argument("--alpha", type=float, default=2.0)
    parser.add_argument("--json", type=pathlib.Path, default=None, help="also write the medians to this file (atomically)")
    parser.add_argument("--recurrent", action="store_true", help="RecurrentRLHG against RecurrentPPO (MlpLstmPolicy)")
    parser.add_argument("--lstm-hidden-size", type=int, default=64, help="with --recurrent: the LSTM's units")
    parser.add_argument(
        "--breakdown", action="store_true", help="instead: CPU time of the rollouts, the updates and one critic step"
    )
    return parser.parse_args(argv)


@dataclass
class Bench:
    """The timed models (``ppo``, ``ppo_again``, ``rlhg``; ``stage1`` is RLHG's Stage I) and their settings."""

    args: argparse.Namespace
    base: type
    ours: type
    hyperparameters: dict[str, Any]
    block: int
    models: dict[str, Any] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [*self.models, "stage1"]

    def steps_per_second(self, name: str) -> float:
        """One timed block of ``name``, in CPU time of this single-threaded process (less disturbed by other VMs)."""
        start = time.process_time()
        if name == "stage1":  # Stage I: rollouts of the frozen policy and the V_phi fit, no policy update
            self.models["rlhg"].estimate_primitive_value(self.block)
        else:
            self.models[name].learn(self.block, reset_num_timesteps=False)
        return self.block / (time.process_time() - start)


def build(args: argparse.Namespace) -> Bench:
    """The two PPOs and RLHG from the first of them, Stage I fitted once and every model warmed up (untimed)."""
    hyperparameters = {"n_steps": args.n_steps, "batch_size": args.batch_size, "n_epochs": args.n_epochs, "seed": 0}
    base, ours, policy = (RecurrentPPO, RecurrentRLHG, "MlpLstmPolicy") if args.recurrent else (PPO, RLHG, "MlpPolicy")
    if args.recurrent:
        hyperparameters["policy_kwargs"] = {"lstm_hidden_size": args.lstm_hidden_size}
    bench = Bench(args, base, ours, hyperparameters, args.block or 2 * args.n_steps * args.n_envs)

    def env():
        return make_vec_env(args.env, n_envs=args.n_envs, seed=0)

    bench.models = {"ppo": base(policy, env(), **hyperparameters), "ppo_again": base(policy, env(), **hyperparameters)}
    rlhg = ours.from_pretrained(bench.models["ppo"], env(), alpha=args.alpha, seed=0)
    rlhg.estimate_primitive_value(args.n_steps * args.n_envs)  # Stage I once, untimed: the benchmark is Stage II
    bench.models["rlhg"] = rlhg
    for model in bench.models.values():  # warm-up (first-call overheads), untimed
        model.learn(args.n_steps * args.n_envs)
    return bench


def time_rounds(bench: Bench) -> tuple[dict[str, list[float]], dict[str, list[float]]]:
    """Each round times every model once, in an order rotated by one per round; the rates and the ratios to ``ppo``."""
    names = bench.names
    rates: dict[str, list[float]] = {name: [] for name in names}
    ratios: dict[str, list[float]] = {"rlhg": [], "ppo_again": [], "stage1": []}
    for round_index in range(bench.args.rounds):
        shift = round_index % len(names)
        sps = {name: bench.steps_per_second(name) for name in names[shift:] + names[:shift]}
        for name, value in sps.items():
            rates[name].append(value)
        for name in ratios:
            ratios[name].append(sps[name] / sps["ppo"])
        print(
            f"round {round_index:2d}: ppo {sps['ppo']:7.0f}  ppo_again {sps['ppo_again']:7.0f}  rlhg {sps['rlhg']:7.0f} "
            f"stage1 {sps['stage1']:7.0f} steps/s   rlhg/ppo {ratios['rlhg'][-1]:.3f}"
        )
    return rates, ratios


def breakdown(bench: Bench) -> dict[str, float]:
    """CPU seconds per ``block`` steps of PPO's and RLHG's rollouts (``collect_rollouts``) and updates (``train``),
    over ``rounds`` blocks of each, and the microseconds of one human critic step on one of PPO's minibatches."""
    spent: dict[str, float] = {}

    def timed(model: Any, name: str, method: str) -> None:
        inner = getattr(model, method)

        def call(*args: Any, **kwargs: Any) -> Any:
            start = time.process_time()
            result = inner(*args, **kwargs)
            spent[f"{name} {method}"] = spent.get(f"{name} {method}", 0.0) + time.process_time() - start
            return result

        setattr(model, method, call)

    for name in ("ppo", "rlhg"):
        for method in ("collect_rollouts", "train"):
            timed(bench.models[name], name, method)
    for _ in range(bench.args.rounds):
        for name in ("ppo", "rlhg"):
            bench.models[name].learn(bench.block, reset_num_timesteps=False)
    parts = {key: value / bench.args.rounds for key, value in spent.items()}
    rlhg = bench.models["rlhg"]
    batches = list(rlhg.rollout_buffer.get(bench.args.batch_size))
    start, repeats = time.process_time(), 20
    for _ in range(repeats):
        for batch in batches:
            rlhg.human_value.critic_step(batch, rlhg._uses_gain(), rlhg.human_max_grad_norm)
    parts["critic step (us)"] = (time.process_time() - start) / (repeats * len(batches)) * 1e6
    for key, value in parts.items():
        print(f"{key}: {value:.3f}" + ("" if "us" in key else f" s per {bench.block} steps"))
    return parts


def report(bench: Bench, rates: dict[str, list[float]], ratios: dict[str, list[float]]) -> None:
    """Print the medians (the ratio last) and, with ``--json``, write them."""
    args, noise, rlhg = bench.args, ratios["ppo_again"], ratios["rlhg"]
    print(
        f"env {args.env}, n_envs {args.n_envs}, n_steps {args.n_steps}, batch {args.batch_size}, epochs {args.n_epochs}, "
        f"block {bench.block} steps, {args.rounds} rounds"
    )
    print(
        f"noise floor: ppo_again/ppo median {statistics.median(noise):.3f} "
        f"(quartiles {np.quantile(noise, 0.25):.3f}..{np.quantile(noise, 0.75):.3f})"
    )
    print(f"stage1/ppo median {statistics.median(ratios['stage1']):.3f} (Stage I does no policy update)")
    print(f"rlhg/ppo quartiles {np.quantile(rlhg, 0.25):.3f}..{np.quantile(rlhg, 0.75):.3f}")
    medians = {name: statistics.median(values) for name, values in rates.items()}
    print("median steps/s (CPU time): " + ", ".join(f"{name} {value:.0f}" for name, value in medians.items()))
    if args.json is not None:
        settings = {**bench.hyperparameters, "n_envs": args.n_envs, "block": bench.block, "rounds": args.rounds}
        record = {
            "env": args.env,
            "algorithms": [bench.base.__name__, bench.ours.__name__],
            "settings": {**settings, "alpha": args.alpha},
            "median_steps_per_second": medians,
            "rlhg_over_ppo": statistics.median(rlhg),
            "rlhg_over_ppo_quartiles": np.quantile(rlhg, [0.25, 0.75]).tolist(),
            "ppo_again_over_ppo": statistics.median(noise),
            "stage1_over_ppo": statistics.median(ratios["stage1"]),
        }
        with atomic_open(args.json, "w") as file:
            json.dump(record, file, indent=2)
    print(f"rlhg = {bench.ours.__name__}, ppo = {bench.base.__name__}")
    print(f"rlhg/ppo steps-per-second ratio: {statistics.median(rlhg):.2f}")


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    th.set_num_threads(1)
    for module in args.imports:
        importlib.import_module(module)
    bench = build(args)
    if args.breakdown:
        breakdown(bench)
        return
    report(bench, *time_rounds(bench))


if __name__ == "__main__":
    main()
