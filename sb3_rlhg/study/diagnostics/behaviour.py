"""
How does each agent play with the human, beyond the returns? (The paper reports that HRE "followed the human all
game".) Per game, from the state around every step of episodes with the headline partner (evaluation seeds):

- Tag: the mean distance of the AI predator to the human predator, the share of steps on which both are within
  :data:`REACH` of the prey together, and the share on which the AI is closer to the prey than the human.
- Overcooked: the human's share of the onions potted and of the soups delivered, the share of steps the AI stays
  put (the "stay" action), and the share of steps the two cooks stand on adjacent cells.
- KAZ: the AI's kills per episode, and the share of them on the human's side (zombies nearer, in x, to the human
  archer than to the AI when they die; a step's kills are split over the zombies gone in it).

A diagnostic for the results pages (docs/results/):

    .venv/bin/python scripts/diagnose_behaviour.py --game Tag --json results/behaviour_Tag.json

``--merge`` keeps the agents of an existing ``--json`` file that this run does not measure (e.g. budget runs trained
again beside a published sweep, with ``--names``), and records both commands.
"""

import argparse
import copy
import json
import pathlib
import shlex
import sys

import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env

import wrappers  # noqa: F401  (registers the ids)
from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.monitor import HumanVecMonitor
from sb3_rlhg.study import runs as study
from sb3_rlhg.study.frontiers.plan import EVAL_SEED, budget_runs, frontier_runs
from sb3_rlhg.study.runs import pretrained_zip
from sb3_rlhg.zoo import resolve_partners

#: distance to the prey that counts as within reach: four times simple_tag's tagging distance (0.075 + 0.05)
REACH = 0.5
#: Overcooked's "stay" action (overcooked_ai Action.INDEX_TO_ACTION)
OVERCOOKED_STAY = 4


def _embedded(env):
    return env.unwrapped.embedded


class TagProbe:
    """Tag: where the AI predator is, relative to the human predator and the prey, before each step."""

    def __init__(self) -> None:
        self.distance: list[float] = []
        self.together: list[bool] = []
        self.closer: list[bool] = []

    def before(self, env, action: int) -> None:
        world = _embedded(env).game.env.unwrapped.world
        agents = {agent.name: agent.state.p_pos for agent in world.agents}
        human, ai, prey = agents["adversary_0"], agents["adversary_1"], agents["agent_0"]
        to_prey = np.linalg.norm(ai - prey), np.linalg.norm(human - prey)
        self.distance.append(float(np.linalg.norm(ai - human)))
        self.together.append(max(to_prey) < REACH)
        self.closer.append(to_prey[0] < to_prey[1])

    def after(self, env, reward: float, info: dict, done: bool) -> None:
        pass

    def summary(self) -> dict[str, float]:
        return {
            "distance_to_human": float(np.mean(self.distance)),
            "within_reach_together": float(np.mean(self.together)),
            "ai_closer_to_prey": float(np.mean(self.closer)),
        }


class OvercookedProbe:
    """Overcooked: who pots the onions and delivers the soups, AI idling and adjacency."""

    def __init__(self) -> None:
        self.onions = np.zeros(2)  # human, AI
        self.soups = np.zeros(2)
        self.episode_soups = np.zeros(2)  # of the finished episodes (the running one's is private: not merged)
        self._episode_soups = np.zeros(2)
        self.steps = self.idle = self.adjacent = self.episodes = 0

    def before(self, env, action: int) -> None:
        embedded = _embedded(env)
        game = embedded.game.env
        human = game.possible_agents.index(embedded.human_seat)
        positions = [np.array(player.position) for player in game.state_.players]
        self.steps += 1
        self.idle += int(action == OVERCOOKED_STAY)
        self.adjacent += int(np.abs(positions[human] - positions[1 - human]).sum() == 1)

    def after(self, env, reward: float, info: dict, done: bool) -> None:
        human_soups = float(info["human_reward"][0])
        if done:  # the env was reset: the soups are in the step's reward and info, the AI's onion of the step is lost
            soups = np.array([human_soups, max(reward - human_soups, 0.0)])
        else:
            embedded = _embedded(env)
            game = embedded.game.env
            human = game.possible_agents.index(embedded.human_seat)
            events = game.last_events
            self.onions += [events["potting_onion"][human], events["potting_onion"][1 - human]]
            soups = np.array([events["soup_delivery"][human], events["soup_delivery"][1 - human]], dtype=float)
        self.soups += soups
        self._episode_soups += soups
        if done:  # per-episode counts only from whole episodes
            self.episodes += 1
            self.episode_soups += self._episode_soups
            self._episode_soups = np.zeros(2)

    def summary(self) -> dict[str, float]:
        share = lambda pair: float(pair[0] / pair.sum()) if pair.sum() else float("nan")  # noqa: E731
        per_episode = lambda count: float(count / self.episodes) if self.episodes else float("nan")  # noqa: E731
        return {
            "human_share_of_onions": share(self.onions),
            "human_share_of_soups": share(self.soups),
            "ai_idle_share": self.idle / self.steps,
            "adjacent_share": self.adjacent / self.steps,
            # the team's soups beside the human's: whether the human's gain is the team's or taken from the AI
            "team_soups_per_episode": per_episode(self.episode_soups.sum()),
            "human_soups_per_episode": per_episode(self.episode_soups[0]),
        }


class KAZProbe:
    """KAZ: the AI's kills, and how many of them are on the human's side of the screen."""

    def __init__(self) -> None:
        self.kills = self.human_side = 0.0
        self.episodes = 0
        self._zombies: dict[int, bool] = {}

    def before(self, env, action: int) -> None:
        embedded = _embedded(env)
        raw = embedded.game.env.unwrapped
        archers = raw.agent_map
        human_x = archers[embedded.human_seat].rect.centerx
        ai_x = archers[env.unwrapped.seat].rect.centerx
        # per zombie on screen: whether it is nearer to the human archer than to the AI
        self._zombies = {id(z): abs(z.rect.centerx - human_x) < abs(z.rect.centerx - ai_x) for z in raw.zombie_list}

    def after(self, env, reward: float, info: dict, done: bool) -> None:
        ai_kills = reward - float(info["human_reward"][0])  # the task reward is the team's kills
        self.kills += ai_kills
        self.episodes += int(done)
        if done or ai_kills <= 0:
            return  # after a game over the env has been reset: its zombies are the new episode's
        alive = {id(z) for z in _embedded(env).game.env.unwrapped.zombie_list}
        gone = [on_human_side for zombie, on_human_side in self._zombies.items() if zombie not in alive]
        if gone:
            self.human_side += ai_kills * float(np.mean(gone))

    def summary(self) -> dict[str, float]:
        return {
            "ai_kills_per_episode": self.kills / max(self.episodes, 1),
            "ai_kills_on_human_side_share": self.human_side / self.kills if self.kills else float("nan"),
        }


PROBES = {
    "Tag": TagProbe,
    "KAZ": KAZProbe,
    **{game: OvercookedProbe for game in study.GAMES if game.startswith("Overcooked-")},
}


def behaviour(game: str, algo: str, zip_path: pathlib.Path, steps: int, seed: int) -> dict[str, float]:
    """The behaviour statistics of one agent over ``steps`` steps of each of 4 envs with the headline partner."""
    from stable_baselines3 import PPO

    from sb3_rlhg import HRE, RLHG

    model = {"ppo": PPO, "hre": HRE, "rlhg": RLHG}[algo].load(zip_path, device="cpu")
    env_id = study.GAMES[game]["env"]
    env_kwargs = resolve_partners(study.GAMES[game]["eval"][study.GAMES[game]["headline"]])
    gate = model.observation_space.shape[0] > _obs_dim_without_gate(env_id, env_kwargs)
    # the monitor checks every step's human_reward (the probes read its goal 0 per step), as every other reader does
    venv = HumanVecMonitor(make_vec_env(env_id, n_envs=4, seed=EVAL_SEED + seed, env_kwargs={**env_kwargs, "task_gate": gate}))
    probes = [PROBES[game]() for _ in venv.envs]
    obs = venv.reset()
    th.manual_seed(seed)
    for _ in range(steps):
        actions, _ = model.predict(obs, deterministic=study.evaluates_by_argmax(game))
        for env, probe, action in zip(venv.envs, probes, actions, strict=True):
            probe.before(env, int(action))
        obs, rewards, dones, infos = venv.step(actions)
        for env, probe, reward, info, done in zip(venv.envs, probes, rewards, infos, dones, strict=True):
            probe.after(env, float(reward), info, bool(done))
    venv.close()
    return _merge(probes)


def _merge(probes: list) -> dict[str, float]:
    """One probe over all env copies: the counters summed, then summarised."""
    merged = copy.deepcopy(probes[0])
    for probe in probes[1:]:
        for key, value in vars(probe).items():
            if key.startswith("_"):
                continue
            current = getattr(merged, key)
            setattr(merged, key, current + value)  # lists concatenate, counts and arrays add
    return merged.summary()


def _obs_dim_without_gate(env_id: str, env_kwargs: dict) -> int:
    import gymnasium as gym

    probe = gym.make(env_id, **env_kwargs)
    dim = int(probe.observation_space.shape[0])
    probe.close()
    return dim


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--game", choices=sorted(PROBES), default="Tag")
    parser.add_argument("--runs", type=pathlib.Path, default=study.ROOT / "runs" / "frontiers")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--names", nargs="+", default=None, help="frontier runs (default: all that exist)")
    parser.add_argument("--alphas", type=float, nargs="+", default=[0.5, 1, 2, 4, 8])
    parser.add_argument("--retentions", type=float, nargs="*", default=[], help="and the budget runs of these targets")
    parser.add_argument("--steps", type=int, default=2500, help="steps per env copy (4 copies)")
    parser.add_argument("--json", type=pathlib.Path, default=None)
    parser.add_argument("--merge", action="store_true", help="keep the agents of --json's file not measured again")
    args = parser.parse_args()
    if args.merge and (args.json is None or not args.json.exists()):
        parser.error("--merge needs an existing --json file to merge into")
    th.set_num_threads(1)
    game = args.game
    table: dict[str, dict] = {"pi_0": behaviour(game, "ppo", pretrained_zip(game), args.steps, 0)}
    print("pi_0", table["pi_0"], flush=True)

    def runs_of(seed: int) -> list:
        return frontier_runs(game, seed, tuple(args.alphas)) + budget_runs(game, seed, tuple(args.retentions))

    for run in runs_of(args.seeds[0]):
        if args.names and run.name not in args.names:
            continue
        rows = []
        for seed in args.seeds:
            (seed_run,) = [r for r in runs_of(seed) if r.name == run.name]
            folder = seed_run.folder(args.runs)
            if (folder / study.RUN_RECORD).exists():
                rows.append(behaviour(game, run.algo, study.finished(folder)["model"], args.steps, seed))
        if rows:
            table[run.name] = {key: float(np.nanmean([row[key] for row in rows])) for key in rows[0]}
            table[run.name]["seeds"] = len(rows)
            print(run.name, table[run.name], flush=True)
    if args.json is not None:
        command = shlex.join(["scripts/diagnose_behaviour.py", *sys.argv[1:]])
        if args.merge:
            earlier = json.loads(args.json.read_text())
            if earlier["steps_per_env"] != args.steps or earlier["game"] != game:
                raise SystemExit(f"{args.json} measured {earlier['game']} at {earlier['steps_per_env']} steps per env")
            table = {**earlier["agents"], **table}  # the earlier order, the rows measured again replaced
            earlier_commands = earlier["command"] if isinstance(earlier["command"], list) else [earlier["command"]]
            command = [*earlier_commands, command]
        record = {"game": game, "partner": study.GAMES[game]["headline"], "steps_per_env": args.steps, "agents": table}
        record["command"] = command
        write_json_atomic(args.json, {**record, **({"reach": REACH} if game == "Tag" else {})})
    print(json.dumps(table, indent=1))
