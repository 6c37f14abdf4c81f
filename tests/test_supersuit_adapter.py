"""
SuperSuit 3.11's vec env against SB3 2.9's VecEnv contract, and our adapter.

Each gap has a test that first asserts the broken behaviour of plain SuperSuit (so the test documents
it, and fails when SuperSuit fixes it: then the workaround can go) and then the right behaviour
of ``wrappers.vec.make_vec_env`` / ``wrappers.vec.supersuit_adapter``.
"""

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import supersuit as ss
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st
from pettingzoo.utils.env import ParallelEnv
from stable_baselines3 import PPO
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
from supersuit.vector import ProcConcatVec

from wrappers.vec import make_vec_env
from wrappers.vec.supersuit_adapter import (
    CorrectedBlackDeath,
    FinalInfoMarkovVectorEnv,
    SB3VecEnvAdapter,
    corrected_black_death_v0,
)

HUMAN_GOALS = 2


class ScriptedParallelEnv(ParallelEnv):
    """
    A tiny ParallelEnv whose ends are set exactly.

    Observation of agent ``i`` at step ``t``: ``[t, i, episode_id, last action]``; ``episode_id`` is drawn
    from the env's RNG at reset (it shows seeding). Reward ``(i + 1) * (1 + action)``. Infos carry
    ``human_reward = [t, 1]`` (reset infos carry zeros, as the partner embedding's may) and ``agent``.

    :param n_agents: number of agents
    :param episode_len: the episode ends after this many steps
    :param end: "truncation" or "termination": how the episode ends for agents still in it
    :param leave_at: agent -> step at which that agent terminates on its own (needs black death)
    :param render_mode: None or "rgb_array" (frames filled with a value from ``episode_id``)
    :param empty_infos: return empty info dicts
    :param close_marker: file created when ``close`` is called
    """

    metadata = {"name": "scripted_v0", "render_modes": ["rgb_array"]}

    def __init__(
        self,
        n_agents: int = 2,
        episode_len: int = 4,
        end: str = "truncation",
        leave_at: dict[str, int] | None = None,
        render_mode: str | None = None,
        empty_infos: bool = False,
        close_marker: str | None = None,
    ):
        self.possible_agents = [f"agent_{i}" for i in range(n_agents)]
        self.agents = []
        self.episode_len = episode_len
        self.end = end
        self.leave_at = leave_at or {}
        self.render_mode = render_mode
        self.empty_infos = empty_infos
        self.close_marker = close_marker
        self.np_random = np.random.default_rng()
        self.last_options: dict | None = None

    def observation_space(self, agent: str) -> spaces.Box:
        return spaces.Box(-np.inf, np.inf, (4,), np.float32)

    def action_space(self, agent: str) -> spaces.Discrete:
        return spaces.Discrete(3)

    def _obs(self, agent: str, action: int = 0) -> np.ndarray:
        return np.array([self.t, self.possible_agents.index(agent), self.episode_id, action], dtype=np.float32)

    def _info(self, agent: str, human_reward: np.ndarray) -> dict[str, Any]:
        return {} if self.empty_infos else {"human_reward": human_reward, "agent": agent}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        self.last_options = options
        self.episode_id = float(self.np_random.random())
        self.t = 0
        self.agents = self.possible_agents[:]
        zeros = np.zeros(HUMAN_GOALS, dtype=np.float32)
        infos = {agent: {**self._info(agent, zeros), "reset_marker": True} for agent in self.agents}
        if self.empty_infos:
            infos = {agent: {} for agent in self.agents}
        return {agent: self._obs(agent) for agent in self.agents}, infos

    def step(self, actions: dict) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:  # SuperSuit's black_death_v3 steps the env once more after it is over
            return {}, {}, {}, {}, {}
        self.t += 1
        at_end = self.t >= self.episode_len
        human_reward = np.array([self.t, 1.0], dtype=np.float32)
        obs, rewards, terms, truncs, infos = {}, {}, {}, {}, {}
        for agent in self.agents:
            action = int(actions[agent])
            leaves = self.leave_at.get(agent) == self.t
            obs[agent] = self._obs(agent, action)
            rewards[agent] = float((self.possible_agents.index(agent) + 1) * (1 + action))
            terms[agent] = leaves or (at_end and self.end == "termination")
            truncs[agent] = not leaves and at_end and self.end == "truncation"
            infos[agent] = self._info(agent, human_reward)
        self.agents = [agent for agent in self.agents if not (terms[agent] or truncs[agent])]
        return obs, rewards, terms, truncs, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return np.full((2, 3, 3), int(self.episode_id * 255), dtype=np.uint8)
        return None

    def close(self) -> None:
        if self.close_marker:
            Path(self.close_marker).touch()


def supersuit_sb3(n_envs: int = 2, num_cpus: int = 0, black_death: bool = False, base_class="stable_baselines3", **kwargs):
    """Plain SuperSuit, as its docs show it."""
    env = ScriptedParallelEnv(**kwargs)
    if black_death:
        env = ss.black_death_v3(env)
    return ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), n_envs, num_cpus=num_cpus, base_class=base_class)


def ours(n_envs: int = 2, black_death: bool = False, monitor: bool = False, seed: int | None = 0, **kwargs):
    return make_vec_env(ScriptedParallelEnv, n_envs, seed=seed, env_kwargs=kwargs, black_death=black_death, monitor=monitor)


def zeros_action(venv) -> np.ndarray:
    return np.zeros(venv.num_envs, dtype=np.int64)


def run(venv, n_steps: int, actions=None) -> list[tuple]:
    """Step ``n_steps`` times; return the (obs, rewards, dones, infos) of each step."""
    actions = zeros_action(venv) if actions is None else actions
    return [venv.step(actions) for _ in range(n_steps)]


# --- VecEnv.__init__ never called: seed, reset(seed=...), set_options, PPO(seed=...) -----------------


def test_seeding_and_options():
    raw = supersuit_sb3()
    with pytest.raises(AttributeError):
        raw.seed(0)
    with pytest.raises(AttributeError):
        raw.reset(seed=0)
    with pytest.raises(AttributeError):
        raw.set_options({"level": 1})
    with pytest.raises(AttributeError):
        PPO("MlpPolicy", raw, seed=0)

    venv = ours(n_envs=3, seed=None)
    assert venv.seed(7) == [7 + i for i in range(venv.num_envs)]
    first = venv.reset()
    venv.seed(7)
    np.testing.assert_array_equal(venv.reset(), first)
    episode_ids = first[:, 2]
    assert np.all(episode_ids[0::2] == episode_ids[1::2]), "the agents of one copy share its episode"
    assert len(set(episode_ids[0::2])) == 3, "copies must get distinct seeds"
    assert not np.array_equal(venv.reset(), first), "seeds are used once"

    venv.set_options({"level": 1})
    venv.reset()
    assert venv.get_attr("last_options") == [{"level": 1}] * venv.num_envs
    venv.reset()
    assert venv.get_attr("last_options") == [None] * venv.num_envs, "options are used once"

    # The adapter also takes concat_vec_envs_v1's output (in-process), whose copies are clones: seed them.
    cloned = SB3VecEnvAdapter(ss.concat_vec_envs_v1(FinalInfoMarkovVectorEnv(ScriptedParallelEnv()), 3))
    cloned.seed(0)
    assert len(set(cloned.reset()[0::2, 2])) == 3


def test_ppo_seed_learns_reproducibly():
    params = []
    for _ in range(2):
        model = PPO("MlpPolicy", ours(monitor=True), seed=0, n_steps=32, batch_size=32, n_epochs=2, device="cpu")
        model.learn(64)
        params.append(np.concatenate([p.detach().numpy().ravel() for p in model.policy.parameters()]))
    np.testing.assert_array_equal(params[0], params[1])


# --- truncation is not termination ------------------------------------------------------------------


@pytest.mark.parametrize("end", ["truncation", "termination"])
def test_time_limit_truncated(end):
    raw = supersuit_sb3(end=end)
    raw.reset()
    *_, (_, _, dones, infos) = run(raw, 4)
    assert dones.all()
    assert all("TimeLimit.truncated" not in info for info in infos), "SuperSuit never sets TimeLimit.truncated"

    venv = ours(end=end)
    venv.reset()
    steps = run(venv, 4)
    for _, _, dones, infos in steps[:-1]:
        assert not dones.any() and not any(info["TimeLimit.truncated"] for info in infos)
    _, _, dones, infos = steps[-1]
    assert dones.all()
    assert [info["TimeLimit.truncated"] for info in infos] == [end == "truncation"] * venv.num_envs
    for slot, info in enumerate(infos):
        np.testing.assert_array_equal(info["terminal_observation"], [4, slot % 2, info["terminal_observation"][2], 0])


# --- dones dtype and VecNormalize's return statistics -----------------------------------------------


def reference_ret_rms(steps: list[tuple], gamma: float) -> RunningMeanStd:
    """VecNormalize's return statistics computed with float dones."""
    rms = RunningMeanStd(shape=())
    returns = np.zeros(len(steps[0][1]))
    for _, rewards, dones, _ in steps:
        returns = returns * gamma + rewards
        rms.update(returns)
        returns = returns * (1.0 - np.asarray(dones, dtype=np.float64))
    return rms


@pytest.mark.filterwarnings("ignore:The `render_mode` attribute is not defined")
def test_bool_dones_and_vec_normalize_returns():
    for make, broken in [(supersuit_sb3, True), (ours, False)]:
        venv = make(n_envs=2, episode_len=3)
        venv.reset()
        assert (venv.step(zeros_action(venv))[2].dtype == np.uint8) == broken

        norm = VecNormalize(make(n_envs=2, episode_len=3), norm_obs=False, gamma=0.9)
        norm.reset()
        run(norm, 10)
        venv = make(n_envs=2, episode_len=3)
        venv.reset()
        expected = reference_ret_rms(run(venv, 10), gamma=0.9)
        matches = bool(np.isclose(norm.ret_rms.mean, expected.mean) and np.isclose(norm.ret_rms.var, expected.var))
        assert matches == (not broken), "SuperSuit's uint8 dones index VecNormalize's returns as integers"
        assert norm.ret_rms.count == expected.count


# --- get_attr, set_attr, env_method, has_attr, get_images, env_is_wrapped ---------------------------


def test_attribute_access():
    raw = supersuit_sb3()
    for call in (
        lambda: raw.get_attr("episode_len"),
        lambda: raw.set_attr("episode_len", 3),
        lambda: raw.env_method("render"),
        lambda: raw.has_attr("episode_len"),
        lambda: raw.get_images(),
    ):
        with pytest.raises(AttributeError):
            call()

    venv = ours(n_envs=2)
    assert venv.get_attr("episode_len") == [4] * 4
    assert venv.get_attr("end", indices=[1, 2]) == ["truncation"] * 2
    assert venv.has_attr("episode_len") and not venv.has_attr("no_such_attribute")
    with pytest.raises(AttributeError):
        venv.get_attr("no_such_attribute")
    venv.set_attr("episode_len", 2, indices=[2])  # slot 2 = copy 1: both of its slots change
    assert venv.get_attr("episode_len") == [4, 4, 2, 2]
    venv.reset()
    _, _, dones, _ = run(venv, 2)[-1]
    assert dones.tolist() == [False, False, True, True]
    assert venv.env_method("observation_space", "agent_0", indices=[0, 3]) == [venv.observation_space] * 2
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * 4
    assert venv.env_is_wrapped(ScriptedParallelEnv) == [True] * 4
    assert venv.get_images() == [None] * 4  # render_mode is None

    # Through PettingZoo/SuperSuit wrappers (aec_to_parallel keeps its env in `aec_env`).
    from mpe2 import simple_tag_v4

    tag = make_vec_env(simple_tag_v4.parallel_env, 1, env_kwargs={"max_cycles": 7, "continuous_actions": False})
    assert tag.get_attr("max_cycles") == [7] * tag.num_envs
    tag.set_attr("max_cycles", 5)
    tag.reset()
    assert [d.all() for _, _, d, _ in run(tag, 5)] == [False] * 4 + [True]


# --- the auto-reset's infos overwrite the final step's ----------------------------------------------


def test_final_infos_survive_the_auto_reset():
    raw = supersuit_sb3()
    raw.reset()
    *_, (_, _, dones, infos) = run(raw, 4)
    assert dones.all()
    assert "reset_marker" in infos[0] and not infos[0]["human_reward"].any(), "SuperSuit merges reset infos over final"

    venv = ours()
    venv.reset()
    assert all(info["reset_marker"] for info in venv.reset_infos)
    for t, (_, _, dones, infos) in enumerate(run(venv, 8), start=1):
        for slot, info in enumerate(infos):
            np.testing.assert_array_equal(info["human_reward"], [(t - 1) % 4 + 1, 1])
            assert info["agent"] == f"agent_{slot % 2}" and "reset_marker" not in info
        if dones.all():
            assert all(info["reset_marker"] and not info["human_reward"].any() for info in venv.reset_infos)


# --- render shows every copy -------------------------------------------------------------------------


def test_render_tiles_every_copy():
    raw = supersuit_sb3(n_envs=3, render_mode="rgb_array")
    raw.reset()
    with pytest.warns(UserWarning):
        frame = raw.render()
    assert frame.shape == (2, 3, 3), "SuperSuit renders the first copy only"
    np.testing.assert_array_equal(frame, raw.venv.vec_envs[0].render())

    venv = ours(n_envs=3, render_mode="rgb_array")
    venv.reset()
    frames = [env.render() for env in (copy.par_env for copy in venv.copies)]
    assert len({int(frame[0, 0, 0]) for frame in frames}) == 3
    images = venv.get_images()
    assert len(images) == venv.num_envs and all(images[2 * c] is images[2 * c + 1] for c in range(3))
    tiled = venv.render()
    assert tiled.shape == (2 * 2, 3 * 2, 3)  # 3 copies tile as 2 x 2 (one blank)
    assert {int(frame[0, 0, 0]) for frame in frames} <= set(np.unique(tiled).tolist())


# --- multiprocessing ---------------------------------------------------------------------------------


def test_supersuit_multiprocessing_is_broken_and_refused(tmp_path):
    proc = supersuit_sb3(n_envs=4, num_cpus=2, base_class="gymnasium")
    try:
        assert isinstance(proc, ProcConcatVec)
        obs, infos = proc.reset(seed=0)
        # Process p seeds its copies seed + p + j: copies 1 (process 0) and 2 (process 1) both get seed 1.
        assert obs[2 * 1, 2] == obs[2 * 2, 2] and obs[0, 2] != obs[2 * 1, 2]
        assert len(infos) == 2 and isinstance(infos[0][0], tuple), "reset infos come back per process, compressed"
        # The processes' only way to close is a message the child does not understand.
        proc.pipes[0].send(("close", None))
        error, _ = proc.pipes[0].recv()
        assert "bad tuple instruction name: close" in str(error)
    finally:
        proc.close()

    proc = supersuit_sb3(n_envs=4, num_cpus=2, base_class="gymnasium", empty_infos=True)
    try:
        proc.reset()
        *_, infos = proc.step(np.zeros(8, dtype=np.int64))
        assert infos[0] is infos[5], "empty info dicts are one shared object"
    finally:
        proc.close()

    with pytest.raises(ValueError, match="multiprocessing"):
        make_vec_env(ScriptedParallelEnv, 4, num_cpus=2)
    with pytest.raises(TypeError, match="multiprocessing"):
        SB3VecEnvAdapter(ss.concat_vec_envs_v1(FinalInfoMarkovVectorEnv(ScriptedParallelEnv()), 2, num_cpus=2))

    # In-process: distinct info dicts, and close reaches every copy.
    marker = tmp_path / "closed"
    venv = ours(n_envs=2, empty_infos=True, close_marker=str(marker))
    venv.reset()
    *_, infos = venv.step(zeros_action(venv))
    assert len({id(info) for info in infos}) == venv.num_envs
    venv.close()
    assert marker.exists()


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
    n_goals = venv.get_attr("num_goals")[0]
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
