"""The adapter's black death, VecMonitor per slot, the per-slot stream invariant, and the real games through it."""

import numpy as np
import pytest
import supersuit as ss
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.vec_env import VecMonitor
from supersuit_env import ScriptedParallelEnv, ours, run, supersuit_sb3

from wrappers.vec import make_vec_env
from wrappers.vec.supersuit_adapter import (
    CorrectedBlackDeath,
    corrected_black_death_v0,
)

# --- black death -------------------------------------------------------------------------------------


@pytest.mark.parametrize("end", ["termination", "truncation"])
def test_black_death(end):
    kwargs = {"n_agents": 3, "episode_len": 5, "end": end, "leave_at": {"agent_1": 2}}

    # SuperSuit: the episode does not end at step 5 but one step later, with zero terminal observations,
    # and terminations are truncations.
    par = ss.black_death_v3(ScriptedParallelEnv(**kwargs))
    par.reset(seed=0)
    for _ in range(5):
        _, _, terms, truncs, _ = par.step(dict.fromkeys(par.possible_agents, 0))
        assert not any(terms.values())
    obs, _, terms, truncs, _ = par.step(dict.fromkeys(par.possible_agents, 0))
    assert terms is truncs and all(terms.values())
    assert not any(o.any() for o in obs.values())
    raw = supersuit_sb3(n_envs=1, black_death=True, **kwargs)
    raw.reset()
    assert [d.all() for _, _, d, _ in run(raw, 6)] == [False] * 5 + [True]

    # Ours: ends at step 5 with the true last observations; each slot says how it ended.
    venv = ours(n_envs=2, black_death=True, **kwargs)
    venv.reset()
    steps = run(venv, 5)
    assert [d.all() for _, _, d, _ in steps] == [False] * 4 + [True]
    for t, (obs, rewards, _, infos) in enumerate(steps[2:], start=3):
        assert not rewards[1::3].any(), "a dead agent gets nothing"
        assert t == 5 or not obs[1::3].any(), "a dead agent sees zeros (at step 5, obs are the next episode's)"
        for slot in (1, 4):  # dead agent_1 still carries the human's reward
            assert "human_reward" in infos[slot] and "agent" not in infos[slot]
            np.testing.assert_array_equal(infos[slot]["human_reward"], infos[slot - 1]["human_reward"])
    _, _, _, infos = steps[-1]
    for copy in range(2):
        agent_0, agent_1, agent_2 = infos[3 * copy : 3 * copy + 3]
        assert agent_0["terminal_observation"][0] == 5 and agent_2["terminal_observation"][1] == 2
        assert not agent_1["terminal_observation"].any()
        truncated = end == "truncation"
        assert [info["TimeLimit.truncated"] for info in (agent_0, agent_1, agent_2)] == [truncated, False, truncated]
    assert isinstance(venv.copies[0].par_env, CorrectedBlackDeath)


def test_black_death_everyone_leaves_before_the_end():
    env = corrected_black_death_v0(ScriptedParallelEnv(n_agents=2, episode_len=9, leave_at={"agent_0": 1, "agent_1": 3}))
    env.reset(seed=0)
    results = [env.step({"agent_0": 0, "agent_1": 0}) for _ in range(3)]
    assert [all(terms.values()) for _, _, terms, _, _ in results] == [False, False, True]
    assert not any(any(truncs.values()) for *_, truncs, _ in results)
    assert env.agents == []


# --- VecMonitor per-slot returns ----------------------------------------------------------------------


def test_vec_monitor_per_slot_returns():
    venv = ours(n_envs=2, monitor=True, episode_len=3)
    assert isinstance(venv, VecMonitor)
    venv.reset()
    actions = np.array([0, 1, 2, 0])
    *_, (_, _, dones, infos) = run(venv, 3, actions)
    assert dones.all()
    # reward (i + 1) * (1 + action) for 3 steps
    assert [info["episode"]["r"] for info in infos] == [3.0, 12.0, 9.0, 6.0]
    assert [info["episode"]["l"] for info in infos] == [3] * 4


# --- invariant: the vec env's per-slot stream is the ParallelEnv's -----------------------------------


@settings(max_examples=25, deadline=None)
@given(
    episode_len=st.integers(1, 5),
    end=st.sampled_from(["termination", "truncation"]),
    leave=st.one_of(st.none(), st.integers(1, 5)),
    actions=st.lists(st.integers(0, 2), min_size=12, max_size=12),
)
def test_slots_match_the_parallel_env(episode_len, end, leave, actions):
    kwargs = {"n_agents": 2, "episode_len": episode_len, "end": end, "leave_at": {"agent_1": leave} if leave else None}
    venv = ours(n_envs=1, black_death=True, seed=3, **kwargs)
    obs = venv.reset()
    env = ScriptedParallelEnv(**kwargs)
    ref_obs, _ = env.reset(seed=3)
    gone: dict[str, tuple[bool, bool]] = {}
    for action in actions:
        np.testing.assert_array_equal(obs, [ref_obs.get(a, np.zeros(4)) for a in env.possible_agents])
        obs, rewards, dones, infos = venv.step(np.array([action, action]))
        ref_obs, ref_rew, ref_terms, ref_truncs, ref_infos = env.step(dict.fromkeys(env.agents, action))
        gone.update({a: (ref_terms[a], ref_truncs[a]) for a in ref_terms if ref_terms[a] or ref_truncs[a]})
        episode_over = not env.agents
        for slot, agent in enumerate(env.possible_agents):
            assert rewards[slot] == ref_rew.get(agent, 0.0)
            np.testing.assert_array_equal(infos[slot]["human_reward"], [env.t, 1])
            assert dones[slot] == episode_over
            if episode_over:
                terminated, truncated = gone[agent]
                assert infos[slot]["TimeLimit.truncated"] == (truncated and not terminated)
                np.testing.assert_array_equal(infos[slot]["terminal_observation"], ref_obs.get(agent, np.zeros(4)))
        if episode_over:
            ref_obs, _ = env.reset()
            gone = {}


# --- real games ----------------------------------------------------------------------------------------


def test_real_games():
    from mpe2 import simple_spread_v4, simple_tag_v4
    from pettingzoo.butterfly import knights_archers_zombies_v11

    spread = make_vec_env(
        simple_spread_v4.parallel_env, 2, seed=0, env_kwargs={"N": 3, "max_cycles": 25, "continuous_actions": False}
    )
    assert spread.num_envs == 6 and spread.observation_space.shape == (18,)

    # simple_tag's predators and prey see different sizes: padded automatically.
    tag = make_vec_env(simple_tag_v4.parallel_env, 2, seed=0, env_kwargs={"max_cycles": 25, "continuous_actions": False})
    assert tag.num_envs == 8 and tag.observation_space.shape == (16,)

    # KAZ: agents die, so black death; the episode is truncated at max_cycles unless everyone dies first.
    kaz = make_vec_env(
        knights_archers_zombies_v11.parallel_env,
        1,
        seed=0,
        env_kwargs={"obs_method": "vector", "max_cycles": 30},
        black_death=True,
    )
    assert isinstance(kaz.venv.copies[0].par_env, CorrectedBlackDeath)
    for venv, episode_len in [(spread, 25), (tag, 25), (kaz, 30)]:
        venv.reset()
        rng = np.random.default_rng(0)
        for t in range(1, episode_len + 1):
            _, _, dones, infos = venv.step(rng.integers(0, venv.action_space.n, venv.num_envs))
            length = t
            if dones.any():
                break
        assert dones.all() and length <= episode_len
        for info in infos:
            assert info["terminal_observation"].shape == venv.observation_space.shape
            assert info["TimeLimit.truncated"] == (length == episode_len and info["terminal_observation"].any())
        assert all("episode" in info for info in infos)
        venv.close()


@pytest.mark.parametrize(
    "game, game_kwargs, black_death",
    [("spread", {"N": 3, "max_cycles": 6}, False), ("kaz", {"num_archers": 3, "max_cycles": 6}, True)],
)
def test_partner_embedded_games(game, game_kwargs, black_death):
    """The partner embedding's ``human_reward``/``human_present`` reach every slot on every step, the last included."""
    from wrappers.embed import embed_partner

    venv = make_vec_env(
        lambda **kwargs: embed_partner(game, "expert", **kwargs),
        2,
        seed=0,
        env_kwargs=game_kwargs,
        black_death=black_death,
    )
    n_goals = venv.get_attr("n_human_goals")[0]
    venv.reset()
    # VecMonitor keeps its own (empty) reset_infos, as every SB3 VecEnvWrapper does: read the adapter's.
    assert all(info["human_reward"].shape == (n_goals,) for info in venv.unwrapped.reset_infos)
    rng = np.random.default_rng(0)
    for t in range(1, 7):
        _, _, dones, infos = venv.step(rng.integers(0, venv.action_space.n, venv.num_envs))
        length = t
        for info in infos:
            assert info["human_reward"].dtype == np.float32 and info["human_reward"].shape == (n_goals,)
            assert info["human_present"] is True
        if dones.all():
            break
    assert dones.all() and length == 6
    assert all(info["TimeLimit.truncated"] == info["terminal_observation"].any() for info in infos)
    venv.close()
