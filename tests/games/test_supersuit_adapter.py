"""
SuperSuit 3.11's vec env against SB3 2.9's VecEnv contract, and our adapter.

Each gap has a test that first asserts the broken behaviour of plain SuperSuit (so the test documents
it, and fails when SuperSuit fixes it: then the workaround can go) and then the right behaviour
of ``wrappers.vec.make_vec_env`` / ``wrappers.vec.supersuit_adapter``.
"""

import gymnasium as gym
import numpy as np
import pytest
import supersuit as ss
from stable_baselines3 import PPO
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecNormalize
from supersuit.vector import ProcConcatVec
from supersuit_env import ScriptedParallelEnv, ours, run, supersuit_sb3, zeros_action

from wrappers.vec import make_vec_env
from wrappers.vec.supersuit_adapter import (
    FinalInfoMarkovVectorEnv,
    SB3VecEnvAdapter,
)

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
