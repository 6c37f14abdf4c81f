"""save_as_ppo: a plain PPO / RecurrentPPO zip that SB3's own load reads, acting exactly as the RLHG agent did."""

import base64
import json
import zipfile

import numpy as np
import pytest
import torch as th
from helpers import FAST_PPO, assert_same_policy
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import HRE, RLHG, CoinShareEnv, RecurrentHRE, RecurrentRLHG
from sb3_rlhg.buffers import RLHGRolloutBuffer

LSTM = {"policy_kwargs": {"lstm_hidden_size": 16}}


def trained(cls: type, env) -> RLHG:
    """A model of ``cls`` trained a little, so that its optimiser state and human side are not empty."""
    recurrent = issubclass(cls, RecurrentRLHG)
    model = cls("MlpLstmPolicy" if recurrent else "MlpPolicy", env, seed=0, **FAST_PPO, **(LSTM if recurrent else {}))
    if model.human_advantage != "hre":
        model.estimate_primitive_value(128)
    return model.learn(128)


def zip_data(path) -> dict:
    with zipfile.ZipFile(path) as archive:
        return json.loads(archive.read("data"))


def pickles(data: dict) -> list[bytes]:
    return [
        base64.b64decode(item[":serialized:"]) for item in data.values() if isinstance(item, dict) and ":serialized:" in item
    ]


def assert_same_optimizer(a, b) -> None:
    state_a, state_b = a.policy.optimizer.state_dict(), b.policy.optimizer.state_dict()
    assert state_a["param_groups"] == state_b["param_groups"] and state_a["state"].keys() == state_b["state"].keys()
    assert state_a["state"], "the optimiser state is empty: nothing to compare"
    for index, entries in state_a["state"].items():
        for key, value in entries.items():
            th.testing.assert_close(state_b["state"][index][key], value, rtol=0, atol=0, msg=f"{index}.{key}")


@pytest.mark.parametrize("cls", [RLHG, HRE])
def test_ppo_load_of_the_export_acts_as_the_rlhg_agent(tmp_path, cls):
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = trained(cls, env)
    path = model.save_as_ppo(tmp_path / "agent")
    assert path == tmp_path / "agent.zip"
    exported = PPO.load(path, device="cpu")

    obs = np.random.default_rng(0).uniform(0, 1, size=(64, *env.observation_space.shape)).astype(np.float32)
    np.testing.assert_array_equal(exported.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    with th.no_grad():
        th.testing.assert_close(
            exported.policy.predict_values(th.as_tensor(obs)), model.policy.predict_values(th.as_tensor(obs)), rtol=0, atol=0
        )
    assert_same_policy(exported, model)
    assert_same_optimizer(exported, model)
    assert exported.num_timesteps == model.num_timesteps and exported.n_steps == model.n_steps
    # continued training works on the plain PPO
    exported.set_env(env)
    exported.learn(64, reset_num_timesteps=False)


@pytest.mark.parametrize("cls", [RLHG, RecurrentRLHG])
def test_the_export_holds_nothing_of_the_human_side(tmp_path, cls):
    """The same data entries as SB3's own save of the plain algorithm; no pickle names sb3_rlhg; no human weights."""
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = trained(cls, env)
    path = model.save_as_ppo(tmp_path / "agent.zip")
    base = cls.pretrained_algorithm
    recurrent = base is RecurrentPPO
    plain = base("MlpLstmPolicy" if recurrent else "MlpPolicy", env, **FAST_PPO, **(LSTM if recurrent else {})).learn(64)
    plain.save(tmp_path / "plain.zip")

    data = zip_data(path)
    assert set(data) == set(zip_data(tmp_path / "plain.zip"))
    assert "sb3_rlhg" not in json.dumps(data)
    assert not [blob for blob in pickles(data) if b"sb3_rlhg" in blob]
    with zipfile.ZipFile(path) as archive, zipfile.ZipFile(tmp_path / "plain.zip") as reference:
        assert sorted(archive.namelist()) == sorted(reference.namelist())
    # the model itself is left as it was
    assert model.rollout_buffer_class is (RLHGRolloutBuffer if cls is RLHG else None) and model.human_value is not None


@pytest.mark.parametrize("cls", [RecurrentRLHG, RecurrentHRE])
def test_recurrent_ppo_load_of_the_export_acts_as_the_agent_with_lstm_states(tmp_path, cls):
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = trained(cls, env)
    exported = RecurrentPPO.load(model.save_as_ppo(tmp_path / "agent"), device="cpu")
    assert_same_policy(exported, model)
    assert_same_optimizer(exported, model)

    rng = np.random.default_rng(1)
    n, hidden = 16, LSTM["policy_kwargs"]["lstm_hidden_size"]
    states_a = states_b = None
    starts = np.ones(n, dtype=bool)
    for step in range(6):  # the LSTM states carried over the steps
        obs = rng.uniform(0, 1, size=(n, *env.observation_space.shape)).astype(np.float32)
        actions_a, states_a = exported.predict(obs, state=states_a, episode_start=starts, deterministic=True)
        actions_b, states_b = model.predict(obs, state=states_b, episode_start=starts, deterministic=True)
        np.testing.assert_array_equal(actions_a, actions_b, err_msg=f"step {step}")
        for a, b in zip(states_a, states_b, strict=True):
            np.testing.assert_array_equal(a, b)
        critic_states = tuple(th.as_tensor(rng.normal(size=(1, n, hidden)), dtype=th.float32) for _ in range(2))
        with th.no_grad():
            values = [
                m.policy.predict_values(th.as_tensor(obs), critic_states, th.as_tensor(starts, dtype=th.float32))
                for m in (exported, model)
            ]
        th.testing.assert_close(values[0], values[1], rtol=0, atol=0)
        starts = np.arange(n) % 3 == 0 if step == 2 else np.zeros(n, dtype=bool)  # some sequences restart midway


@pytest.mark.parametrize("cls", [RLHG, RecurrentRLHG])
def test_from_pretrained_reads_the_export(tmp_path, cls):
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = trained(cls, env)
    path = model.save_as_ppo(tmp_path / "agent")
    again = cls.from_pretrained(path, env)
    assert_same_policy(again, model)
    assert_same_optimizer(again, model)
    assert again.n_steps == model.n_steps and again.lr_schedule(0.5) == model.lr_schedule(0.5)
