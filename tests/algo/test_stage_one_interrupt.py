"""Stage I interrupted (a real SIGINT, as Ctrl-C) re-raises, the model as before; its progress bar counts what it collects."""

import signal

import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, ProgressBarCallback
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import RLHG, CoinShareEnv


@pytest.fixture(autouse=True)
def python_handles_ctrl_c():
    """Python's own SIGINT handler (KeyboardInterrupt), as in a user's process: pytest-xdist's workers ignore SIGINT."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


class CtrlCAt(BaseCallback):
    """Sends this process SIGINT (as Ctrl-C does) at the ``n``-th step: Python raises KeyboardInterrupt right there."""

    def __init__(self, n: int) -> None:
        super().__init__()
        self.n = n

    def _on_step(self) -> bool:
        if self.n_calls == self.n:
            signal.raise_signal(signal.SIGINT)
        return True


def coin_env(seed: int = 0):
    return make_vec_env(CoinShareEnv, n_envs=2, seed=seed)


def pretrained_rlhg(**kwargs) -> RLHG:
    pi_0 = PPO("MlpPolicy", coin_env(), n_steps=64, batch_size=64, seed=0)
    return RLHG.from_pretrained(pi_0, coin_env(1), seed=0, **kwargs)


def test_ctrl_c_in_learns_stage_one_re_raises_with_the_model_as_before(tmp_path, monkeypatch):
    model = pretrained_rlhg(primitive_value_timesteps=100_000)
    fit = model._fit_primitive_value
    fits = []

    def fit_then_ctrl_c() -> None:  # learn() takes no Stage I callback: Ctrl-C after V_phi's second update
        fit()
        fits.append(1)
        if len(fits) == 2:
            signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(model, "_fit_primitive_value", fit_then_ctrl_c)
    rng_before = th.random.get_rng_state()
    with pytest.raises(KeyboardInterrupt):
        model.learn(128)
    assert len(fits) == 2
    assert model.stage == "enhance" and model.num_timesteps == 0 and model._episode_num == 0
    assert not model.primitive_value_fitted and model.stage_one_pending  # a partial V_phi is not a fitted one
    assert th.equal(th.random.get_rng_state(), rng_before)  # Stage I's own torch RNG, forked
    # the user can save it; loaded, learn() runs Stage I again (from its start), then Stage II
    monkeypatch.undo()
    model.save(tmp_path / "interrupted.zip")
    loaded = RLHG.load(tmp_path / "interrupted.zip", env=coin_env(2))
    assert loaded.stage_one_pending and loaded.stage == "enhance"
    loaded.primitive_value_timesteps = 128
    loaded.learn(128)
    assert loaded.primitive_value_fitted and loaded.num_timesteps == 128


def test_ctrl_c_in_estimate_primitive_value_unmarks_a_refit_and_restores_the_step_count():
    model = RLHG("MlpPolicy", coin_env(), n_steps=64, batch_size=64, seed=0)
    model.estimate_primitive_value(128)
    model.learn(128)
    assert model.primitive_value_fitted and model.num_timesteps == 128
    with pytest.raises(KeyboardInterrupt):
        model.estimate_primitive_value(10_000, callback=CtrlCAt(100))
    assert model.stage == "enhance" and model.num_timesteps == 128
    assert not model.primitive_value_fitted  # refitted on part of Stage I: no longer taken for fitted


class RecordingBar(ProgressBarCallback):
    """SB3's progress bar, recording its total and count when it closes."""

    def _on_training_end(self) -> None:
        self.total, self.count = self.pbar.total, self.pbar.n
        super()._on_training_end()


@pytest.mark.filterwarnings("ignore:rich is experimental")
def test_stage_one_progress_bar_total_is_what_it_collects():
    model = RLHG("MlpPolicy", coin_env(), n_steps=64, batch_size=64, seed=0)  # rollouts of 2 * 64 steps
    bar = RecordingBar()
    model.estimate_primitive_value(200, callback=bar)
    assert (bar.total, bar.count) == (256, 256)  # two whole rollouts, not "256/200"
    bar = RecordingBar()
    model.estimate_primitive_value(256, callback=bar)
    assert (bar.total, bar.count) == (256, 256)
