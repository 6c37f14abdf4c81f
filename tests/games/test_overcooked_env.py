"""Overcooked env: import without gym, the data's dynamics, featurisation, registration, embedding, errors."""

import subprocess
import sys
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wrappers
from wrappers.overcooked import LAYOUT_NAMES, OvercookedGame
from wrappers.overcooked.env import (
    DATA_GRIDS,
    LAYOUTS,
    HumanDataGridworld,
    OvercookedGridworld,
    OvercookedParallelEnv,
    WalkingDistances,
    overcooked_package_dir,
)

N, S, E, W, STAY, INTERACT = range(6)
# cramped_room: player_0 starts at (1, 2), player_1 at (3, 1); pot (2, 0), onions (0, 1) and (4, 1),
# dishes (1, 3), serving (3, 3)
ONION_TO_POT = [W, INTERACT, E, N, INTERACT]  # from (2, 1) facing the pot: fetch an onion, pot it
FIRST_ONION = [N, W, INTERACT, E, N, INTERACT]  # from the start
DISH_AND_SERVE = [W, S, INTERACT, E, N, INTERACT, S, E, S, INTERACT]  # from (2, 1): dish, soup, serve


class Script:
    """A partner that plays a fixed list of actions, then stays."""

    def __init__(self, actions):
        self.actions = list(actions)

    def reset(self, seed=None):
        self.t = 0

    def __call__(self, obs, info):
        self.t += 1
        return self.actions[self.t - 1] if self.t <= len(self.actions) else STAY


def play(env, p0_actions):
    """Step the raw env with player_0's actions while player_1 stays; return the per-step infos."""
    out = []
    for a in p0_actions:
        out.append(env.step({"player_0": a, "player_1": STAY}))
    return out


def pot(env):
    return env.state_.objects.get((2, 0))


def test_imports_without_gym_and_writes_nothing_into_the_package():
    planners = overcooked_package_dir() / "data" / "planners"
    before = sorted(p.name for p in planners.iterdir())
    code = (
        "import sys; sys.modules['gym'] = None\n"  # any `import gym` now fails
        "import wrappers, gymnasium as gym\n"
        "for layout in wrappers.overcooked.LAYOUT_NAMES:\n"
        "    env = gym.make(f'rlhg/Overcooked-{layout}-v0', partner='random'); env.reset(seed=0); env.step(0)\n"
        "print('ok', 'gym' in sys.modules and sys.modules['gym'] is not None)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["ok", "False"]
    assert sorted(p.name for p in planners.iterdir()) == before  # no planner pickles cached


def test_grids_are_the_package_layout_files():
    from overcooked_ai_py.utils import read_layout_dict

    for layout, file in LAYOUTS.items():
        if file is None:  # random3: only in the data
            continue
        grid = [row.strip() for row in read_layout_dict(file)["grid"].split("\n")]
        assert tuple(grid) == DATA_GRIDS[layout], layout


def test_pot_starts_with_the_third_onion_and_a_soup_is_delivered():
    env = OvercookedParallelEnv("cramped_room")
    env.reset()
    play(env, FIRST_ONION)
    assert pot(env).ingredients == ["onion"] and pot(env).is_idle
    play(env, [INTERACT])  # empty-handed interact on a partly filled pot: nothing (1.1.0 would start it)
    assert pot(env).is_idle
    play(env, ONION_TO_POT)
    assert pot(env).is_idle and len(pot(env).ingredients) == 2
    play(env, ONION_TO_POT)
    # the third onion starts the pot in the same step, as in the data (tick 1 once the step is over)
    assert pot(env).is_cooking and pot(env)._cooking_tick == 1
    play(env, [STAY] * 18)
    assert pot(env).is_cooking
    play(env, [STAY])
    assert pot(env).is_ready
    steps = play(env, DISH_AND_SERVE)
    rewards = [step[1]["player_0"] for step in steps]
    assert rewards == [0.0] * 9 + [1.0]  # one soup, delivered on the last action
    assert steps[-1][4]["player_0"]["events"] == {"soup_delivery": True}
    assert pot(env) is None


def test_package_dynamics_differ():
    """The package's own rule (an empty-handed interact starts any pot) is what we override."""
    ours, theirs = OvercookedParallelEnv("cramped_room"), OvercookedParallelEnv("cramped_room")
    theirs.mdp = OvercookedGridworld(
        terrain=ours.mdp.terrain_mtx, start_player_positions=ours.mdp.start_player_positions, start_all_orders=[]
    )
    for env in (ours, theirs):
        env.reset()
        play(env, [*FIRST_ONION, INTERACT])
    assert pot(ours).is_idle and pot(theirs).is_cooking


def test_human_reward_and_task_reward_through_the_embedding():
    plan = [*FIRST_ONION, *ONION_TO_POT, *ONION_TO_POT, *[STAY] * 19, *DISH_AND_SERVE]
    env = gym.make("rlhg/Overcooked-cramped_room-v0", partner=Script(plan), max_cycles=60)
    obs, info = env.reset(seed=0)
    assert obs.shape == (96,) and env.unwrapped.n_human_goals == 2
    human, task, steps, truncated = np.zeros(2), 0.0, 0, False
    while not truncated:
        obs, reward, terminated, truncated, info = env.step(STAY)
        assert not terminated and info["human_reward"].shape == (2,)
        human += info["human_reward"]
        task += reward
        steps += 1
    assert steps == 60
    assert human.tolist() == [1.0, 3.0]  # one soup delivered, three onions potted by the human
    assert task == 1.0  # the team's soups


def test_ai_seat_soups_count_for_the_team_not_the_human():
    plan = [*FIRST_ONION, *ONION_TO_POT, *ONION_TO_POT, *[STAY] * 19, *DISH_AND_SERVE]
    # the human (player_1) stands still; the AI (player_0) cooks alone
    env = gym.make("rlhg/Overcooked-cramped_room-v0", partner=Script([]), human_seat="player_1", max_cycles=60)
    env.reset(seed=3)
    human, task = np.zeros(2), 0.0
    for a in plan:
        _, reward, _, _, info = env.step(a)
        human += info["human_reward"]
        task += reward
    assert task == 1.0 and human.tolist() == [0.0, 0.0]


def test_reward_shaping_adds_the_package_shaped_rewards_in_soup_units():
    env = OvercookedParallelEnv("cramped_room", reward_shaping=1.0)
    env.reset()
    steps = play(env, FIRST_ONION)
    assert steps[-1][1]["player_0"] == pytest.approx(3 / 20)  # PLACEMENT_IN_POT_REW = 3, a soup = 20
    game = OvercookedGame("cramped_room", reward_shaping=0.5)
    game.reward_shaping = 0.0  # annealed
    assert game.env.reward_shaping == 0.0


@pytest.mark.parametrize("layout", LAYOUT_NAMES)
def test_registered_envs_pass_gymnasium_checks(layout):
    env = gym.make(f"rlhg/Overcooked-{layout}-v0", partner="random", max_cycles=30)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    for _ in range(30):
        obs, _, _, truncated, _ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
    assert truncated


def test_lossless_observation_and_text_render():
    env = gym.make("rlhg/Overcooked-random3-v0", partner="random", observation="lossless", render_mode="ansi")
    obs, _ = env.reset(seed=0)
    width, height = 8, 5
    assert obs.shape == (width * height * 26,)
    masks = obs.reshape(width, height, 26)
    # the AI seat (player_1, at (1, 3)) sees its own layer first, then the human's (player_0, at (6, 3))
    assert masks[1, 3, 0] == 1 and masks[6, 3, 1] == 1 and masks[:, :, :2].sum() == 2
    assert "↑0" in env.render() and "↑1" in env.render()  # the package's state_string


@pytest.mark.parametrize("layout", LAYOUT_NAMES)
@pytest.mark.parametrize("counters", [False, True])
def test_walking_distances_featurise_like_the_package_motion_planner(layout, counters, monkeypatch):
    """Our BFS distances give the package's 96-dim features exactly (its MotionPlanner needs scipy)."""
    from overcooked_ai_py.planning.planners import MotionPlanner  # needs scipy: a dev dependency (through rliable)

    monkeypatch.setattr(np, "Inf", np.inf, raising=False)  # MotionPlanner predates NumPy 2
    env = OvercookedParallelEnv(layout, counter_goals=counters)
    goals = env.mdp.get_counter_locations() if counters else []
    planner = MotionPlanner(env.mdp, counter_goals=goals)
    mine = WalkingDistances(env.mdp, goals)
    for start, goal in planner.all_plans:
        assert mine.gridworld_distance(start, goal) == planner.get_gridworld_distance(start, goal)
    rng = np.random.default_rng(0)
    env.reset()
    for _ in range(300):
        env.step({"player_0": int(rng.integers(6)), "player_1": int(rng.integers(6))})
        theirs = env.mdp.featurize_state(env.state_, SimpleNamespace(motion_planner=planner), num_pots=2)
        ours = env.observe(env.state_)
        for seat, features in zip(env.possible_agents, theirs, strict=True):
            np.testing.assert_array_equal(ours[seat], features.astype(np.float32))


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match=r"Unknown Overcooked layout 'kitchen'.*cramped_room"):
        wrappers.SingleAIEnv(game="overcooked", layout="kitchen", partner="random")
    with pytest.raises(ValueError, match=r"Unknown Overcooked layout 'kitchen'.*random3"):
        OvercookedParallelEnv("kitchen")
    with pytest.raises(ValueError, match=r"Unknown Overcooked observation 'pixels'.*featurized"):
        OvercookedGame("cramped_room", observation="pixels")
    env = OvercookedParallelEnv("cramped_room")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"Unknown Overcooked observation 'pixels'.*lossless"):
        env.observe(env.state_, "pixels")
    assert env.observe(env.state_, "lossless")["player_0"].shape == (5, 4, 26)
    with pytest.raises(ValueError, match=r"no scripted 'novice' partner.*'random'"):
        gym.make("rlhg/Overcooked-cramped_room-v0", partner="novice")
    with pytest.raises(ValueError, match=r"Unknown human seat 'player_2'.*player_0"):
        wrappers.embed_partner("overcooked", "random", human_seat="player_2")
    env = OvercookedParallelEnv("cramped_room")
    env.reset()
    with pytest.raises(ValueError, match=r"Action 7 of player_0.*0\.\.5"):
        env.step({"player_0": 7, "player_1": 0})
    with pytest.raises(KeyError, match="player_1"):
        env.step({"player_0": 0})


def test_missing_package_is_a_clear_import_error(monkeypatch):
    import importlib.util

    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None)
    with pytest.raises(ImportError, match=r"overcooked-ai is not installed: pip install overcooked-ai==1.1.0 --no-deps"):
        overcooked_package_dir()


def test_human_data_gridworld_is_the_package_class():
    env = OvercookedParallelEnv("random0")
    assert isinstance(env.mdp, HumanDataGridworld) and isinstance(env.mdp, OvercookedGridworld)
    assert env.mdp.terrain_mtx[0] == list("XXXPX")


def test_random_seats_swap_the_cooks_per_episode_and_keep_everything_in_seat_order():
    """With ``random_seats`` a swapped episode is the unswapped game with the seats' roles exchanged: each seat sees,
    scores and is scored as the other cook; the draws are seeded and both outcomes occur."""
    swapping = OvercookedParallelEnv("asymmetric_advantages", random_seats=True, horizon=40, reward_shaping=1.0)
    plain = OvercookedParallelEnv("asymmetric_advantages", horizon=40, reward_shaping=1.0)
    draws = []
    for episode in range(8):
        obs, _ = swapping.reset(seed=episode)
        ref, _ = plain.reset()
        draws.append(swapping.swapped)
        mirror = {"player_0": "player_1", "player_1": "player_0"} if swapping.swapped else {s: s for s in ref}
        rng = np.random.default_rng(episode)
        while swapping.agents:
            for seat in obs:
                np.testing.assert_array_equal(obs[seat], ref[mirror[seat]])
            actions = {seat: int(rng.integers(6)) for seat in swapping.agents}
            obs, reward, _, _, infos = swapping.step(actions)
            ref, ref_reward, _, _, ref_infos = plain.step({mirror[s]: a for s, a in actions.items()})
            assert reward == {mirror[s]: r for s, r in ref_reward.items()}
            for seat in obs:
                assert infos[seat] == ref_infos[mirror[seat]]
                for name, flags in swapping.last_events.items():
                    assert flags[int(seat[-1])] == plain.last_events[name][int(mirror[seat][-1])]
    again = OvercookedParallelEnv("asymmetric_advantages", random_seats=True)
    assert [again.reset(seed=episode) and again.swapped for episode in range(8)] == draws  # seeded
    assert True in draws and False in draws
    assert plain.swapped is False


def test_random_seats_reach_the_gym_view_and_its_human_goals():
    env = gym.make("rlhg/Overcooked-random0-v0", partner="bc", random_seats=True, max_cycles=20)
    env.reset(seed=0)
    raw = env.unwrapped.embedded.game.env
    seen = set()
    for episode in range(6):
        env.reset(seed=episode)
        seen.add(raw.swapped)
        truncated = False
        while not truncated:
            _, _, _, truncated, info = env.step(env.action_space.sample())
            assert info["human_reward"].shape == (2,)
    assert seen == {True, False}
