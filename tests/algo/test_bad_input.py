"""Bad input never corrupts a model: each raises a clear error naming the argument, before anything is trained,
and zips are read without unpickling anything unless asked to."""

from __future__ import annotations

import base64
import json
import pathlib
import zipfile

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
import torch as th
from helpers import FAST_PPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import HRE, RLHG, CoinShareEnv


@pytest.fixture(scope="module")
def pi0(tmp_path_factory):
    model = PPO("MlpPolicy", make_vec_env(CoinShareEnv, n_envs=2, seed=0), seed=0, **FAST_PPO).learn(128)
    path = tmp_path_factory.mktemp("pi0") / "pi0.zip"
    model.save(path)
    return model, path


def snapshot(module: th.nn.Module) -> dict[str, th.Tensor]:
    return {name: value.detach().clone() for name, value in module.state_dict().items()}


def assert_unchanged_and_finite(module: th.nn.Module, before: dict[str, th.Tensor]) -> None:
    for name, value in module.state_dict().items():
        assert th.isfinite(value).all(), name
        assert th.equal(value, before[name]), name


# ---------------------------------------------------------------- hyperparameters


BAD_HYPERPARAMETERS = [
    ("alpha", float("nan")),
    ("alpha", float("inf")),
    ("alpha", "2"),
    ("alpha", -1.0),
    ("goal_weights", [float("nan")]),
    ("goal_weights", [float("inf")]),
    ("goal_weights", ["a"]),
    ("goal_weights", "1"),
    ("human_gamma", float("nan")),
    ("human_gamma", 1.5),
    ("human_gamma", -0.1),
    ("human_gamma", "0.9"),
    ("human_gae_lambda", float("nan")),
    ("human_gae_lambda", 2.0),
    ("human_learning_rate", float("nan")),
    ("human_learning_rate", float("inf")),
    ("human_learning_rate", 0.0),
    ("human_learning_rate", "1e-3"),
    ("dual_clip", float("nan")),
    ("dual_clip", float("inf")),
    ("dual_clip", "3"),
    ("dual_clip", 0.5),
]


@pytest.mark.parametrize("name, value", BAD_HYPERPARAMETERS, ids=[f"{n}={v!r}" for n, v in BAD_HYPERPARAMETERS])
def test_bad_hyperparameter_is_refused_before_anything_is_built(pi0, name, value):
    ppo, _ = pi0
    before = snapshot(ppo.policy)
    env = make_vec_env(CoinShareEnv, n_envs=1, seed=0)
    with pytest.raises(ValueError, match=rf"^{name} must be .*{value!r}" if name != "dual_clip" else rf"^{name} must be"):
        RLHG.from_pretrained(ppo, env, **{name: value})
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        HRE("MlpPolicy", env, **{name: value})
    assert_unchanged_and_finite(ppo.policy, before)


def test_boundary_values_are_accepted():
    env = make_vec_env(CoinShareEnv, n_envs=1)
    model = RLHG("MlpPolicy", env, alpha=0, human_gamma=1, human_gae_lambda=0.0, goal_weights=np.array([0.5]), dual_clip=3)
    assert (model.alpha, model.human_gamma, model.human_gae_lambda, model.dual_clip) == (0.0, 1.0, 0.0, 3.0)
    np.testing.assert_array_equal(model.goal_weights, [0.5])


# ---------------------------------------------------------------- the env's infos


class _SetInfo(gym.Wrapper):
    """Puts ``key: value`` into every step's info."""

    def __init__(self, env: gym.Env, key: str, value) -> None:
        super().__init__(env)
        self.key, self.value = key, value

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info[self.key] = self.value
        return obs, reward, terminated, truncated, info


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("human_present", None, r"info\['human_present'\] .* must be a bool .*None"),
        ("human_present", 1, r"info\['human_present'\] .* must be a bool .*1 \(int\)"),
        ("human_present", "yes", r"info\['human_present'\] .* must be a bool"),
        ("human_reward", "abc", r"info\['human_reward'\] .* must be a number .*'abc'"),
        ("human_reward", None, r"info\['human_reward'\] .* must be a number .*None"),
        ("human_reward", ["a"], r"info\['human_reward'\] .* must be a number"),
    ],
)
def test_bad_info_is_refused_at_the_first_step(key, value, message):
    env = make_vec_env(lambda: _SetInfo(CoinShareEnv(), key, value), n_envs=2, seed=0)
    model = HRE("MlpPolicy", env, seed=0, **FAST_PPO)
    policy, human = snapshot(model.policy), snapshot(model.human_value)
    with pytest.raises(TypeError, match=message):
        model.learn(256)
    assert model.num_timesteps == 0
    assert_unchanged_and_finite(model.policy, policy)
    assert_unchanged_and_finite(model.human_value, human)


def test_stage1_without_a_human_step_is_an_error(pi0):
    ppo, _ = pi0
    env = make_vec_env(lambda: CoinShareEnv(beta=0.0, task_gate=True), n_envs=2, seed=0)  # agent-only episodes only
    model = RLHG.from_pretrained(ppo, env, primitive_value_timesteps=256)
    policy, human = snapshot(model.policy), snapshot(model.human_value)
    with pytest.raises(RuntimeError, match=r"Stage I collected no step with the human present.*beta"):
        model.learn(256)
    assert not model.primitive_value_fitted and model.num_timesteps == 0
    assert_unchanged_and_finite(model.policy, policy)
    assert_unchanged_and_finite(model.human_value, human)


@pytest.mark.parametrize("max_cycles", [0, -5, 2.5, True])
@pytest.mark.parametrize("env_id", ["rlhg/Tag-v0", "rlhg/KAZ-v0", "rlhg/Spread-v0", "rlhg/Overcooked-cramped_room-v0"])
def test_max_cycles_must_be_a_positive_integer(env_id, max_cycles):
    import wrappers  # noqa: F401  (registers the ids)

    partner = "novice" if "Overcooked" not in env_id else "random"
    with pytest.raises(ValueError, match=rf"max_cycles must be a positive integer .*{max_cycles!r}"):
        gym.make(env_id, partner=partner, max_cycles=max_cycles)


# ---------------------------------------------------------------- zips


def test_from_pretrained_on_a_truncated_zip_names_the_file(pi0, tmp_path):
    _, path = pi0
    truncated = tmp_path / "cut.zip"
    truncated.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(ValueError, match=rf"{truncated}.*not a complete SB3 model zip"):
        RLHG.from_pretrained(truncated, make_vec_env(CoinShareEnv, n_envs=1))
    with pytest.raises(FileNotFoundError, match="missing.zip"):
        RLHG.from_pretrained(tmp_path / "missing.zip", make_vec_env(CoinShareEnv, n_envs=1))


@pytest.mark.parametrize("algo", [RLHG, HRE])
def test_from_pretrained_on_an_rlhg_zip_takes_its_actor_critic(pi0, tmp_path, algo):
    ppo, _ = pi0
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    trained = RLHG.from_pretrained(ppo, env, primitive_value_timesteps=128, n_steps=64, batch_size=64).learn(128)
    trained.save(tmp_path / "rlhg.zip")
    model = algo.from_pretrained(tmp_path / "rlhg.zip", env)
    for name, value in trained.policy.state_dict().items():
        assert th.equal(model.policy.state_dict()[name], value), name
    assert model.n_steps == 64 and model.from_pretrained_agent and not model.primitive_value_fitted


MARKER_KEY = "unpickled_marker"


def booby_trapped_zip(source: pathlib.Path, target: pathlib.Path, marker: pathlib.Path) -> None:
    """``source`` with pickled fields that create ``marker`` when unpickled (its readable fields kept)."""

    def trap(value: object) -> dict[str, str]:
        return {":serialized:": base64.b64encode(cloudpickle.dumps(_Touch(marker, value))).decode()}

    with zipfile.ZipFile(source) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    data[MARKER_KEY] = trap(None)
    data["clip_range"] = {**data["clip_range"], **trap(0.2)}  # a field that loading does read
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(target, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)


def _touch_and_return(path: pathlib.Path, value: object) -> object:
    path.touch()
    return value


class _Touch:
    """Unpickles as ``value``, creating ``path`` on the way (what a malicious zip could do)."""

    def __init__(self, path: pathlib.Path, value: object) -> None:
        self.path, self.value = path, value

    def __reduce__(self):
        return (_touch_and_return, (self.path, self.value))


def test_no_loading_path_unpickles(pi0, tmp_path):
    from sb3_rlhg import zoo
    from wrappers import PolicyPartner

    ppo, path = pi0
    marker = tmp_path / "pwned"
    trapped = tmp_path / "trapped.zip"
    booby_trapped_zip(path, trapped, marker)
    env = make_vec_env(CoinShareEnv, n_envs=1, seed=0)

    model = RLHG.from_pretrained(trapped, env)  # the API
    assert th.equal(next(iter(model.policy.state_dict().values())), next(iter(ppo.policy.state_dict().values())))
    assert model.clip_range(1.0) == pytest.approx(0.2)  # read from the schedule's readable text
    zoo.from_pretrained(HRE, str(trapped), env)  # the zoo's pretrained_agent
    filler = zoo.resolve_partners({"filler": "pretrained"}, pretrained_agent=str(trapped))["filler"]  # filler: pretrained
    assert isinstance(filler, PolicyPartner)
    zoo.init_actor_from(PPO("MlpPolicy", env, **FAST_PPO), str(trapped))  # init_policy_from
    assert not marker.exists()

    # the trap is real: the explicit opt-in unpickles it
    RLHG.from_pretrained(trapped, env, allow_pickle=True)
    assert marker.exists()
