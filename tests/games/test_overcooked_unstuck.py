"""The committed Overcooked clones unblock when stuck, as Carroll et al.'s 2019 BC agents did; bad clone input."""

import gymnasium as gym
import numpy as np
import pytest

from wrappers import NoisyPartner
from wrappers.overcooked import clone_path
from wrappers.overcooked.env import OvercookedParallelEnv
from wrappers.overcooked.game import UNSTUCK_TIME
from wrappers.overcooked.partner import ClonePartner, check_clone, clone_settings, player_pose

PATH = str(clone_path("cramped_room", "bc"))


def start_obs(observation: str = "featurized") -> tuple[OvercookedParallelEnv, dict]:
    env = OvercookedParallelEnv("cramped_room", horizon=400, observation=observation)
    obs, _ = env.reset(seed=0)
    return env, obs


def test_player_pose_reads_position_and_orientation_from_either_observation():
    from overcooked_ai_py.mdp.actions import Direction

    env, obs = start_obs("featurized")
    lossless_env, lossless = start_obs("lossless")
    seen = set()
    for _ in range(3):  # player 0 presses east: it turns, then moves
        players = env.state_.players
        expected = [(*p.position, Direction.DIRECTION_TO_INDEX[p.orientation]) for p in players]
        assert [player_pose(obs[seat]) for seat in ("player_0", "player_1")] == expected
        seen.add(player_pose(lossless["player_0"]))
        obs, *_ = env.step({"player_0": 2, "player_1": 4})
        lossless, *_ = lossless_env.step({"player_0": 2, "player_1": 4})
    assert len(seen) >= 2  # the lossless pose changed as the player turned and moved
    with pytest.raises(ValueError, match="Cannot read a player's pose from an observation of 5 values"):
        player_pose(np.zeros(5))


def test_a_stuck_clone_leaves_its_last_actions_out():
    _, obs = start_obs()
    frozen = obs["player_0"]  # the same observation again and again: the player never moves nor turns
    clone = ClonePartner.load(PATH, deterministic=False, stuck_time=3)
    assert clone.stuck_time == 3 and "stuck_time=3" in repr(clone)
    p = clone.probabilities(frozen)
    p = p / p.sum()
    for seed in range(30):
        clone.reset(seed=seed)
        actions = [clone(frozen, {}) for _ in range(4)]  # the history fills: never unblocked before
        assert clone.unblocked == 0
        blocked = set(actions[-3:])
        unblocked = clone.unblock(p, player_pose(frozen))
        assert all(unblocked[a] == 0 for a in blocked) and unblocked.sum() == pytest.approx(1)
        kept = [a for a in range(6) if a not in blocked]
        assert np.allclose(unblocked[kept], p[kept] / p[kept].sum())
        assert clone(frozen, {}) not in blocked and clone.unblocked == 1


def test_a_moving_clone_is_not_unblocked():
    env, obs = start_obs()
    other, _ = start_obs()
    moved = other.step({"player_0": 2, "player_1": 4})[0]["player_0"]  # player 0 turned or moved east
    assert player_pose(moved) != player_pose(obs["player_0"])
    clone = ClonePartner.load(PATH, deterministic=False, stuck_time=3)
    clone.reset(seed=0)
    for k in range(40):
        clone(obs["player_0"] if k % 2 else moved, {})
    assert clone.unblocked == 0 and len(clone.history) == 4


def test_off_when_disabled_and_seeded_draws_reproduce():
    _, obs = start_obs()
    frozen = obs["player_0"]
    off, plain = ClonePartner.load(PATH, deterministic=False), ClonePartner.load(PATH, deterministic=False, stuck_time=0)
    on, again = (ClonePartner.load(PATH, deterministic=False, stuck_time=3) for _ in range(2))
    played = {}
    for name, clone in (("off", off), ("plain", plain), ("on", on), ("again", again)):
        clone.reset(seed=7)
        played[name] = [clone(frozen, {}) for _ in range(200)]
    assert off.stuck_time == 0 and off.unblocked == 0 and not off.history
    assert played["off"] == played["plain"]
    assert played["on"] == played["again"]  # the same seed, the same draws
    assert played["on"][:4] == played["off"][:4]  # the rule changes nothing until the history is full
    assert played["on"] != played["off"] and on.unblocked > 0
    on.reset(seed=7)  # a new episode forgets the history
    assert not on.history and [on(frozen, {}) for _ in range(200)] == played["on"]
    copy = on.fresh()
    assert copy.stuck_time == 3 and copy.history is not on.history and not copy.history


def test_the_committed_clones_unblock_by_default_and_can_be_told_not_to():
    assert UNSTUCK_TIME == 3
    env = gym.make("rlhg/Overcooked-random0-v0", partner="h_proxy")
    assert env.unwrapped.embedded.partner.stuck_time == 3
    env = gym.make("rlhg/Overcooked-random0-v0", partner="bc", partner_stuck_time=0)
    assert env.unwrapped.embedded.partner.stuck_time == 0
    with pytest.raises(ValueError, match="partner_stuck_time must be >= 0"):
        gym.make("rlhg/Overcooked-random0-v0", partner_stuck_time=-1)
    with pytest.raises(ValueError, match="needs a sampling plain-MLP clone"):
        ClonePartner.load(PATH, deterministic=True, stuck_time=3)
    with pytest.raises(ValueError, match="stuck_time must be >= 0"):
        ClonePartner.load(PATH, deterministic=False, stuck_time=-2)


def test_a_clone_of_another_layout_or_observation_is_refused_naming_both():
    assert clone_settings(PATH)["layout"] == "cramped_room"
    check_clone(PATH, "cramped_room")
    with pytest.raises(ValueError, match=r"layout='cramped_room', the game has layout='random3'"):
        check_clone(PATH, "random3")
    with pytest.raises(ValueError, match=r"observation='featurized', the game has observation='lossless'"):
        check_clone(PATH, "cramped_room", observation="lossless")


def test_each_env_of_a_vec_env_gets_its_own_copy_of_an_unblocking_clone():
    """An unblocking clone remembers its last poses: one object shared by the envs of a vec env would mix two games'."""
    from stable_baselines3.common.env_util import make_vec_env

    clone = ClonePartner.load(PATH, deterministic=False, stuck_time=UNSTUCK_TIME)
    env = make_vec_env("rlhg/Overcooked-cramped_room-v0", n_envs=2, seed=0, env_kwargs={"partner": clone})
    seats = [inner.embedded.partner for inner in env.get_attr("unwrapped")]
    assert seats[0] is not seats[1] and clone not in seats and seats[0].policy is clone.policy
    env.reset()
    for _ in range(5):
        env.step(np.zeros(2, dtype=np.int64))
    seats = [inner.embedded.partner for inner in env.get_attr("unwrapped")]
    assert seats[0].history is not seats[1].history and all(len(s.history) == UNSTUCK_TIME + 1 for s in seats)
    noisy = NoisyPartner(clone, 0.25, 6)  # a noisier unblocking clone is copied with the clone it perturbs
    env = make_vec_env("rlhg/Overcooked-cramped_room-v0", n_envs=2, env_kwargs={"partner": noisy})
    seats = [inner.embedded.partner for inner in env.get_attr("unwrapped")]
    assert seats[0] is not seats[1] and seats[0].partner is not seats[1].partner and seats[0].epsilon == 0.25
    sampling = ClonePartner.load(PATH, deterministic=False)  # no unblocking: nothing kept within a game, shared
    env = make_vec_env("rlhg/Overcooked-cramped_room-v0", n_envs=2, env_kwargs={"partner": sampling})
    assert all(inner.embedded.partner is sampling for inner in env.get_attr("unwrapped"))
