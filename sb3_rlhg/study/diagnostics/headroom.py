"""
How much can a teammate raise the human's return at all? Plays the study's human partner with fixed, scripted
teammates in the AI seat (one that always idles, and the game's scripted novice and expert players; Overcooked has
no scripted players, so there only the idle one, which stays put and leaves the kitchen to the human) and prints
their task and human returns, to set the study's learned agents against. If even an idle teammate, which leaves
every target to the human, gives the human less than 1.3x what the pretrained agent leaves it, the 1.3x target
can only be met by actively helping, not by stepping back. A diagnostic for the results pages (docs/results/):

    .venv/bin/python scripts/diagnose_headroom.py --game KAZ --episodes 50 --json results/headroom_KAZ.json
    .venv/bin/python scripts/diagnose_headroom.py --game Overcooked-random0 --partner H_proxy --teammates idle
"""

import argparse
import json
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv

import wrappers  # noqa: F401  (registers the ids)
from sb3_rlhg.demos.cloning import IDLE_ACTIONS
from sb3_rlhg.evaluation import evaluate_human_gain
from sb3_rlhg.files import atomic_open
from sb3_rlhg.study import runs as study
from sb3_rlhg.zoo import resolve_partners

TEAMMATES = ("idle", "novice", "expert")


class IdleTeammate:
    """The AI seat's player that always takes the game's no-op (Overcooked: stay)."""

    def __init__(self, idle_action: int) -> None:
        self.idle_action = idle_action

    def reset(self, seed: int | None = None) -> None:
        pass


class ResetTeammate(gym.Wrapper):
    """Resets the scripted teammate (its reaction-delay history and its noise seed) with every episode."""

    def __init__(self, env: gym.Env, teammate: Any, seed: int) -> None:
        super().__init__(env)
        self.teammate, self.seed, self.episodes = teammate, seed, 0

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self.teammate.reset(seed=self.seed * 100_000 + self.episodes)
        self.episodes += 1
        return self.env.reset(**kwargs)


class ScriptedTeammate:
    """An SB3-style ``predict`` over one scripted player per env copy, so ``evaluate_human_gain`` can play it."""

    def __init__(self, players: list[Any], obs_shape: tuple[int, ...], idle: bool) -> None:
        self.players, self.obs_shape, self.idle = players, obs_shape, idle

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        if self.idle:
            return np.array([player.idle_action for player in self.players]), None
        return np.array([player(o.reshape(self.obs_shape), {}) for player, o in zip(self.players, obs, strict=True)]), None


def play(game: str, teammate: str, partner: str, episodes: int, seed: int) -> dict[str, Any]:
    env_id, env_kwargs = study.GAMES[game]["env"], resolve_partners(study.GAMES[game]["eval"][partner])
    envs = [gym.make(env_id, **env_kwargs) for _ in range(4)]
    single = envs[0].unwrapped
    if teammate == "idle":
        players: list[Any] = [IdleTeammate(IDLE_ACTIONS.get(single.embedded.game.name, 0)) for _ in envs]
    elif game.startswith("Overcooked-"):
        raise ValueError(f"{game} has no scripted {teammate!r} player: its headroom teammate is 'idle'")
    else:
        players = [env.unwrapped.embedded.game.scripted_partner(teammate, single.seat) for env in envs]
    # the AI seat's observation, shaped as the scripted players read it (KAZ: rows of 5)
    obs_shape = single.embedded.game.env.observation_space(single.seat).shape  # the embedding flattens it
    hooked = [ResetTeammate(env, player, seed + i) for i, (env, player) in enumerate(zip(envs, players, strict=True))]
    vec_env = DummyVecEnv([lambda env=env: env for env in hooked])
    vec_env.seed(10_000 + seed)
    returns = evaluate_human_gain(ScriptedTeammate(players, obs_shape, teammate == "idle"), vec_env, episodes)  # type: ignore[arg-type]
    vec_env.close()
    return {
        "teammate": teammate,
        "partner": partner,
        "episodes": episodes,
        "task_mean": float(returns.task.mean()),
        "task_std": float(returns.task.std()),
        "human_mean": float(returns.human.mean()),
        "human_std": float(returns.human.std()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--game", default="KAZ", choices=["KAZ", "Tag", *(g for g in study.GAMES if "Overcooked" in g)])
    parser.add_argument("--partner", default="novice", help="the human partner (an evaluation partner of the study)")
    parser.add_argument("--teammates", nargs="+", default=list(TEAMMATES), choices=TEAMMATES)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=pathlib.Path, default=None)
    args = parser.parse_args()
    th.set_num_threads(1)
    rows = []
    for teammate in args.teammates:
        row = play(args.game, teammate, args.partner, args.episodes, args.seed)
        rows.append(row)
        print(
            f"{args.game} {args.partner} human + {teammate:6s} teammate:"
            f" task {row['task_mean']:6.2f} +- {row['task_std']:5.2f}"
            f"  human {row['human_mean']:6.2f} +- {row['human_std']:5.2f} ({args.episodes} episodes)",
            flush=True,
        )
    if args.json is not None:
        with atomic_open(args.json, "w") as file:
            json.dump({"game": args.game, "partner": args.partner, "seed": args.seed, "teammates": rows}, file, indent=2)
