"""The recurrent algorithms on the zoo: ``--algo rlhg_lstm`` / ``hre_lstm`` from a ``ppo_lstm`` pi_0, their configs,
samplers and enjoy (with LSTM states)."""

import pathlib
import re
import sys

import optuna
import pytest
import yaml
from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER
from rl_zoo3.utils import ALGOS
from sb3_contrib import RecurrentPPO

from sb3_rlhg import RecurrentHRE, RecurrentRLHG, zoo
from sb3_rlhg.evaluation import evaluate_human_gain

ROOT = pathlib.Path(__file__).resolve().parents[2]
STUDY = ROOT / "zoo_configs" / "study"
FLICKER = "rlhg-TagFlicker-v0"


def run_train(monkeypatch: pytest.MonkeyPatch, *argv) -> None:
    monkeypatch.setattr(sys, "argv", ["sb3_rlhg.train", *map(str, argv)])
    zoo.train()


def test_the_recurrent_algorithms_and_their_samplers_are_registered():
    zoo.register()
    assert ALGOS["rlhg_lstm"] is RecurrentRLHG and ALGOS["hre_lstm"] is RecurrentHRE and ALGOS["ppo_lstm"] is RecurrentPPO
    trial = optuna.trial.FixedTrial(
        {
            "batch_size_pow": 6,
            "n_steps_pow": 7,
            "one_minus_gamma": 0.01,
            "one_minus_gae_lambda": 0.05,
            "learning_rate": 1e-3,
            "ent_coef": 0.01,
            "clip_range": 0.2,
            "n_epochs": 4,
            "max_grad_norm": 0.5,
            "alpha": 2.0,
            "human_learning_rate": 1e-3,
            "human_advantage": "gain",
        }
    )
    sampled = HYPERPARAMS_SAMPLER["rlhg_lstm"](trial, 5, 4, {})
    assert sampled["batch_size"] == 64 and sampled["human_advantage"] == "gain"
    RecurrentRLHG("MlpLstmPolicy", "rlhg/CoinShare-v0", **sampled)  # every sampled key is a constructor argument


@pytest.mark.parametrize("algo", ["ppo_lstm", "hre_lstm", "rlhg_lstm"])
def test_recurrent_configs_use_only_known_keys(algo):
    zoo.register()
    allowed = zoo._constructor_parameters(ALGOS[algo]) | {"n_envs", "n_timesteps", "env_kwargs", *zoo.RLHG_ZOO_KEYS}
    for env_id, entry in yaml.safe_load((STUDY / f"{algo}.yml").read_text()).items():
        assert set(entry) <= allowed, (env_id, set(entry) - allowed)
        assert entry["policy"] == "MlpLstmPolicy"


@pytest.mark.trains
def test_rlhg_lstm_from_a_ppo_lstm_zip_through_the_cli(tmp_path, monkeypatch, capsys):
    pi0 = tmp_path / "pi0"
    run_train(
        monkeypatch,
        "--algo",
        "ppo_lstm",
        "--env",
        "rlhg/TagFlicker-v0",
        "-conf",
        STUDY / "ppo_lstm.yml",
        "-n",
        2048,
        "-f",
        pi0,
        "--seed",
        0,
        "--eval-freq",
        -1,
        "--verbose",
        0,
    )
    zip_path = pi0 / "ppo_lstm" / f"{FLICKER}_1" / f"{FLICKER}.zip"
    run_train(
        monkeypatch,
        "--algo",
        "rlhg_lstm",
        "--env",
        "rlhg/TagFlicker-v0",
        "-conf",
        STUDY / "rlhg_lstm.yml",
        "-n",
        2048,
        "-f",
        tmp_path / "logs",
        "--seed",
        1,
        "--eval-freq",
        -1,
        "--verbose",
        0,
        "-params",
        f"pretrained_agent:'{zip_path}'",
        "primitive_value_timesteps:1024",
    )
    run = tmp_path / "logs" / "rlhg_lstm" / f"{FLICKER}_1"
    model = RecurrentRLHG.load(run / f"{FLICKER}.zip")
    assert model.primitive_value_fitted and model.policy.lstm_actor.hidden_size == 64  # the pi_0's LSTM
    progress = (run / "progress.csv").read_text()
    assert "human/primitive_value_loss" in progress and "human/ep_return_mean" in progress
    # evaluation and enjoy carry the LSTM states
    from stable_baselines3.common.env_util import make_vec_env

    returns = evaluate_human_gain(model, make_vec_env("rlhg/TagFlicker-v0", n_envs=2, seed=3), n_eval_episodes=4)
    assert len(returns.human) == 4 and (returns.length == 100).all()
    capsys.readouterr()
    argv = ["--algo", "rlhg_lstm", "--env", "rlhg/TagFlicker-v0", "-f", tmp_path / "logs", "--exp-id", 1, "-n", 250]
    monkeypatch.setattr(sys, "argv", ["sb3_rlhg.enjoy", *map(str, argv), "--no-render"])
    zoo.enjoy()
    out = capsys.readouterr().out
    assert re.search(r"2 episodes: task return [\d.]+ \+/- [\d.]+, human return [\d.]+ \+/- [\d.]+", out), out[-500:]
