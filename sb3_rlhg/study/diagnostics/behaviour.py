"""
How does each agent play with the human, beyond the returns? (The paper reports that HRE "followed the human all
game".) On Tag, from the world state before every step of the evaluation episodes: the mean distance of the AI
predator to the human predator, the share of steps on which both are within :data:`REACH` of the prey together,
and the share on which the AI is closer to the prey than the human. A diagnostic for docs/results.md:

    .venv/bin/python scripts/diagnose_behaviour.py --runs runs/frontiers --seeds 0 1 2 3 4 --json results/behaviour_Tag.json
"""

import argparse
import json
import pathlib

import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env

import wrappers  # noqa: F401  (registers the ids)
from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.study import runs as study
from sb3_rlhg.study.tradeoff import EVAL_SEED, frontier_runs, pretrained_zip
from sb3_rlhg.zoo import resolve_partners

#: distance to the prey that counts as within reach: four times simple_tag's tagging distance (0.075 + 0.05)
REACH = 0.5


def _world(env) -> object:
    return env.unwrapped.embedded.game.env.unwrapped.world


def tag_behaviour(algo: str, zip_path: pathlib.Path, steps: int, seed: int) -> dict[str, float]:
    """The Tag behaviour statistics of one agent over ``steps`` steps of each of 4 envs with the novice."""
    from stable_baselines3 import PPO

    from sb3_rlhg import HRE, RLHG

    model = {"ppo": PPO, "hre": HRE, "rlhg": RLHG}[algo].load(zip_path, device="cpu")
    env_kwargs = resolve_partners(study.GAMES["Tag"]["eval"]["novice"])
    gate = model.observation_space.shape[0] > _obs_dim_without_gate(env_kwargs)
    venv = make_vec_env("rlhg/Tag-v0", n_envs=4, seed=EVAL_SEED + seed, env_kwargs={**env_kwargs, "task_gate": gate})
    obs = venv.reset()
    distance, together, closer = [], [], []
    th.manual_seed(seed)
    for _ in range(steps):
        for env in venv.envs:
            agents = {agent.name: agent.state.p_pos for agent in _world(env).agents}
            human, ai, prey = agents["adversary_0"], agents["adversary_1"], agents["agent_0"]
            to_prey = np.linalg.norm(ai - prey), np.linalg.norm(human - prey)
            distance.append(float(np.linalg.norm(ai - human)))
            together.append(max(to_prey) < REACH)
            closer.append(to_prey[0] < to_prey[1])
        actions, _ = model.predict(obs, deterministic=study.evaluates_by_argmax("Tag"))
        obs, *_ = venv.step(actions)
    venv.close()
    return {
        "distance_to_human": float(np.mean(distance)),
        "within_reach_together": float(np.mean(together)),
        "ai_closer_to_prey": float(np.mean(closer)),
    }


def _obs_dim_without_gate(env_kwargs: dict) -> int:
    import gymnasium as gym

    probe = gym.make("rlhg/Tag-v0", **env_kwargs)
    dim = int(probe.observation_space.shape[0])
    probe.close()
    return dim


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=pathlib.Path, default=study.ROOT / "runs" / "frontiers")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--names", nargs="+", default=None, help="frontier runs (default: all)")
    parser.add_argument("--steps", type=int, default=2500, help="steps per env copy (4 copies; 100-step episodes)")
    parser.add_argument("--json", type=pathlib.Path, default=None)
    args = parser.parse_args()
    th.set_num_threads(1)
    table: dict[str, dict] = {"pi_0": tag_behaviour("ppo", pretrained_zip("Tag"), args.steps, 0)}
    print("pi_0", table["pi_0"], flush=True)
    for run in frontier_runs("Tag", args.seeds[0]):
        if args.names and run.name not in args.names:
            continue
        rows = []
        for seed in args.seeds:
            (seed_run,) = [r for r in frontier_runs("Tag", seed) if r.name == run.name]
            zip_path = study.final_zip(seed_run, args.runs)
            if zip_path.exists():
                rows.append(tag_behaviour(run.algo, zip_path, args.steps, seed))
        if rows:
            table[run.name] = {key: float(np.mean([row[key] for row in rows])) for key in rows[0]}
            table[run.name]["seeds"] = len(rows)
            print(run.name, table[run.name], flush=True)
    if args.json is not None:
        write_json_atomic(args.json, {"game": "Tag", "reach": REACH, "steps_per_env": args.steps, "agents": table})
    print(json.dumps(table, indent=1))
