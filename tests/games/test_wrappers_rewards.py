"""The human and task rewards equal independent counts from the raw game, run in lockstep with the
same seed and the same actions (recorded from the embedded env) over whole episodes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from mpe2 import simple_spread_v4, simple_tag_v4
from pettingzoo.butterfly import knights_archers_zombies_v11

from wrappers import KAZArcherPartner, Skill, embed_partner


def record_episode(env: Any, seed: int, ai_policy: Any) -> tuple[list[dict], list[dict], list[dict]]:
    """Play one episode; return the joint actions the game received, the AI infos and rewards per step."""
    joint: list[dict] = []
    game_step = env.game.env.step

    def spy(actions: dict) -> Any:
        joint.append(dict(actions))
        return game_step(actions)

    env.game.env.step = spy
    infos_log, rewards_log = [], []
    obs, _ = env.reset(seed=seed)
    while env.agents:
        obs, rewards, _, _, infos = env.step({a: ai_policy(a, obs[a]) for a in env.agents})
        infos_log.append(infos)
        rewards_log.append(rewards)
    env.game.env.step = game_step
    return joint, infos_log, rewards_log


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kaz_human_and_team_kills_match_raw_game(seed: int) -> None:
    env = embed_partner("kaz", "expert", max_cycles=900)
    # the AI archer is a (noisy) scripted aimer too, so both archers score and compete for zombies
    ai = KAZArcherPartner(Skill(action_noise=0.3))
    ai.reset(seed)
    joint, infos, rewards = record_episode(env, seed, lambda a, o: ai(o.reshape(23, 5), {}))
    human = np.array([i["archer_1"]["human_reward"][0] for i in infos])
    team = np.array([r["archer_1"] for r in rewards])

    raw = knights_archers_zombies_v11.parallel_env(obs_method="vector", num_archers=2, num_knights=0, max_cycles=900)
    raw.reset(seed=seed)
    seen: set = set()  # the sprites themselves (ids of collected zombies get reused)
    for t, actions in enumerate(joint):
        human_alive = "archer_0" in raw.agents
        _, raw_rewards, _, _, _ = raw.step(actions)
        seen |= set(raw.unwrapped.zombie_list)
        if human_alive:
            # archer_0 acts first in a cycle, so its raw reward is exactly this cycle's kills
            assert human[t] == raw_rewards["archer_0"], f"step {t}"
        # team kills so far = zombies that disappeared (a zombie only leaves the screen by being killed)
        assert team[: t + 1].sum() == len(seen) - len(raw.unwrapped.zombie_list), f"step {t}"
    assert human.sum() > 5  # the expert really scores
    assert team.sum() > human.sum()  # and so does the AI archer


def test_kaz_human_seat_archer_1_lagged_raw_reward() -> None:
    # archer_1's raw reward arrives one step late (reported when it is next selected); ours does not lag
    env = embed_partner("kaz", "expert", human_seat="archer_1", max_cycles=400)
    joint, infos, _ = record_episode(env, 5, lambda a, o: 5)
    human = [next(iter(i.values()))["human_reward"][0] for i in infos if i]
    raw = knights_archers_zombies_v11.parallel_env(obs_method="vector", num_archers=2, num_knights=0, max_cycles=400)
    raw.reset(seed=5)
    raw_human = []
    for actions in joint:
        _, rewards, _, _, _ = raw.step(actions)
        raw_human.append(rewards.get("archer_1", 0))
    assert sum(human) > 3
    assert raw_human[1 : len(human)] == human[: len(human) - 1]


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_tag_human_tags_match_benchmark_data(seed: int) -> None:
    env = embed_partner("tag", "expert", max_cycles=100, prey_max_speed=0.7)
    rng = np.random.default_rng(seed)
    joint, infos, rewards = record_episode(env, seed, lambda a, o: int(rng.integers(5)))
    raw = simple_tag_v4.parallel_env(
        num_adversaries=2, num_good=1, num_obstacles=1, max_cycles=100, continuous_actions=False, benchmark_data=True
    )
    raw.unwrapped.world.agents[-1].max_speed = 0.7
    raw.reset(seed=seed)
    for t, actions in enumerate(joint):
        _, raw_rewards, _, _, raw_infos = raw.step(actions)
        # simple_tag's own per-predator collision count (benchmark_data) is who tagged
        assert infos[t]["adversary_1"]["human_reward"][0] == raw_infos["adversary_0"]["benchmark_data"]
        any_tag = max(raw_infos["adversary_0"]["benchmark_data"], raw_infos["adversary_1"]["benchmark_data"])
        assert rewards[t]["adversary_1"] == any_tag
        # every predator gets 10 per colliding (prey, predator) pair
        pairs = raw_infos["adversary_0"]["benchmark_data"] + raw_infos["adversary_1"]["benchmark_data"]
        assert raw_rewards["adversary_0"] == 10 * pairs
    assert sum(i["adversary_1"]["human_reward"][0] for i in infos) > 0


@pytest.mark.parametrize("N", [2, 3])
def test_spread_closeness_and_task_match_raw_game(N: int) -> None:
    env = embed_partner("spread", "novice", N=N, max_cycles=25, preferred_landmark=1, radius=0.5)
    rng = np.random.default_rng(N)
    joint, infos, rewards = record_episode(env, 7, lambda a, o: int(rng.integers(5)))
    raw = simple_spread_v4.parallel_env(N=N, max_cycles=25, continuous_actions=False)
    raw.reset(seed=7)
    closeness = []
    for t, actions in enumerate(joint):
        obs, raw_rewards, _, _, _ = raw.step(actions)
        # the human's own observation holds its landmark's relative position
        dist = np.linalg.norm(obs["agent_0"][6:8].astype(np.float64))
        expected = max(0.0, 1.0 - dist / 0.5)
        got = infos[t]["agent_1"]["human_reward"][0]
        assert got == pytest.approx(expected, abs=1e-5)
        closeness.append(got)
        for seat in rewards[t]:
            assert rewards[t][seat] == pytest.approx(raw_rewards[seat])
    assert len(joint) == 25
    assert max(closeness) > 0


@pytest.mark.parametrize(("game", "settings"), [("kaz", {"max_cycles": 300}), ("tag", {"max_cycles": 100})])
def test_team_counts_include_the_human(game: str, settings: dict) -> None:
    # the task counts every kill/tag of the team, so it is never below the human's own count
    env = embed_partner(game, "expert", **settings)
    rng = np.random.default_rng(0)
    for seed in range(3):
        _, infos, rewards = record_episode(env, seed, lambda a, o: int(rng.integers(env.action_space(a).n)))
        for info, reward in zip(infos, rewards, strict=True):
            for seat in info:
                assert 0 <= info[seat]["human_reward"][0] <= reward[seat]


def test_spread_closeness_is_bounded_and_peaks_on_the_landmark() -> None:
    env = embed_partner("spread", "expert", max_cycles=25)
    values = []
    for seed in range(5):
        _, infos, _ = record_episode(env, seed, lambda a, o: 0)
        values += [i["agent_1"]["human_reward"][0] for i in infos]
    assert min(values) >= 0.0 and max(values) <= 1.0
    assert max(values) > 0.9  # the expert reaches its landmark
