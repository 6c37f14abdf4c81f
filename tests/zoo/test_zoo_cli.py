"""
The zoo CLI's edges: Ctrl-C (a real SIGINT to a real process) in Stage I and in Stage II, ``--help`` without torch,
what a failed run leaves behind, and the evaluation's env kwargs as printed.
"""

import ast
import contextlib
import io
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import pytest
import yaml
from stable_baselines3 import PPO

from sb3_rlhg import RLHG, CoinShareEnv, zoo
from sb3_rlhg.cli_help import zoo_parser

ROOT = pathlib.Path(__file__).resolve().parents[2]
PYTHON = sys.executable
COIN = "rlhg-CoinShare-v0"  # rl-zoo3's folder name for rlhg/CoinShare-v0
TAG = "rlhg-Tag-v0"
STARTUP = 300  # seconds for a CLI process to reach a given point: a loaded machine takes ~30 s to import torch and SB3


def run_train(monkeypatch: pytest.MonkeyPatch, *argv: object) -> None:
    """``python -m sb3_rlhg.train *argv`` in this process."""
    monkeypatch.setattr(sys, "argv", ["sb3_rlhg.train", *map(str, argv)])
    zoo.train()


def coin_config(folder: pathlib.Path, **entry: object) -> pathlib.Path:
    """A CoinShare RLHG config from a PPO zip (untrained: Stage I and II run all the same), one env, 64-step rollouts."""
    pretrained = folder / "ppo.zip"
    if not pretrained.exists():
        PPO("MlpPolicy", CoinShareEnv(), n_steps=64, batch_size=64, seed=0).save(pretrained)
    hyperparams = {"n_envs": 1, "policy": "MlpPolicy", "pretrained_agent": str(pretrained), "n_steps": 64}
    config = folder / "coin.yml"
    config.write_text(yaml.safe_dump({"rlhg/CoinShare-v0": {**hyperparams, "batch_size": 64, "n_epochs": 1, **entry}}))
    return config


def tag_config(folder: pathlib.Path, algo: str = "ppo", **entry: object) -> pathlib.Path:
    """A small Tag config of its own (zoo_configs/ may change): one env, 64-step rollouts, the expert partner."""
    hyperparams = {"n_envs": 1, "n_timesteps": 64, "policy": "MlpPolicy", "n_steps": 64, "batch_size": 64, "n_epochs": 1}
    config = folder / f"tag_{algo}.yml"
    config.write_text(yaml.safe_dump({"rlhg/Tag-v0": {**hyperparams, "env_kwargs": {"partner": "expert"}, **entry}}))
    return config


class CLIProcess:
    """``python -m sb3_rlhg.train`` in a subprocess, its output (stdout and stderr) read as it comes."""

    def __init__(self, cwd: pathlib.Path, *argv: object) -> None:
        env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1"}
        self.process = subprocess.Popen(
            [PYTHON, "-m", "sb3_rlhg.train", *map(str, argv)],
            cwd=cwd,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            # a shell without job control starts background jobs ignoring SIGINT: give the CLI a terminal's Ctrl-C
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )
        self.lines: list[str] = []
        self._reader = threading.Thread(target=lambda: self.lines.extend(self.process.stdout), daemon=True)  # type: ignore[arg-type]
        self._reader.start()

    @property
    def output(self) -> str:
        return "".join(self.lines)

    def wait_for(self, text: str, timeout: float = STARTUP) -> None:
        """Until ``text`` is in the output (polled, not a fixed sleep: the machine may be loaded)."""
        deadline = time.monotonic() + timeout
        while text not in self.output:
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.process.kill()
                self._reader.join(10)
                pytest.fail(f"{text!r} never came (exit status {self.process.poll()}):\n{self.output[-3000:]}")
            time.sleep(0.1)

    def ctrl_c(self, timeout: float = 120) -> int:
        """SIGINT, as Ctrl-C sends it; returns the exit status."""
        self.process.send_signal(signal.SIGINT)
        try:
            status = self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            raise
        self._reader.join(10)
        return status


# ------------------------------------------------------------------------------------------ Ctrl-C


def test_ctrl_c_in_stage_one_stops_in_one_line_and_leaves_no_run_folder(tmp_path: pathlib.Path) -> None:
    config = coin_config(tmp_path, n_timesteps=64, primitive_value_timesteps=10_000_000)
    run = CLIProcess(tmp_path, "--algo", "rlhg", "--env", "rlhg/CoinShare-v0", "-conf", config, "-f", "logs", "--seed", 0)
    run.wait_for("primitive_value_loss")  # Stage I's first V_phi update is logged
    assert (tmp_path / "logs" / "rlhg" / f"{COIN}_1" / "stage1").is_dir()
    status = run.ctrl_c()
    assert status == 130, run.output[-3000:]
    assert "Traceback" not in run.output
    message = [line for line in run.lines if line.startswith("Interrupted")]
    assert message == [
        f"Interrupted in Stage I (V_phi not fitted, nothing trained, no model saved): removed the run folder "
        f"logs/rlhg/{COIN}_1; run the same command again to start over\n"
    ]
    assert not (tmp_path / "logs").exists()  # the log folder was made by this run, and is empty again


def test_ctrl_c_in_stage_two_saves_the_model_as_rl_zoo3_does(tmp_path: pathlib.Path) -> None:
    config = coin_config(tmp_path, n_timesteps=10_000_000, primitive_value_timesteps=64)
    run = CLIProcess(tmp_path, "--algo", "rlhg", "--env", "rlhg/CoinShare-v0", "-conf", config, "-f", "logs", "--seed", 0)
    run.wait_for("policy_gradient_loss")  # Stage II's first PPO update is logged
    status = run.ctrl_c()
    assert status == 0, run.output[-3000:]
    assert "Traceback" not in run.output and f"Saving to logs/rlhg/{COIN}_1" in run.output
    folder = tmp_path / "logs" / "rlhg" / f"{COIN}_1"
    model = RLHG.load(folder / f"{COIN}.zip", device="cpu")
    assert model.primitive_value_fitted and not model.stage_one_pending and model.num_timesteps >= 64
    assert (folder / "stage1" / "0.monitor.csv").is_file()


# ------------------------------------------------------------------------------------------ --help


@pytest.mark.parametrize("script", ["train", "enjoy"])
def test_help_lists_our_algorithms_without_importing_torch(script: str) -> None:
    code = (
        "import runpy, sys\n"
        f"sys.argv = ['{script}.py', '--help']\n"
        "try:\n"
        f"    runpy.run_module('sb3_rlhg.{script}', run_name='__main__', alter_sys=True)\n"
        "except SystemExit as exit:\n"
        "    print('exit', exit.code)\n"
        "print('heavy', sorted({'torch', 'stable_baselines3', 'rl_zoo3', 'wrappers'} & set(sys.modules)))\n"
    )
    done = subprocess.run([PYTHON, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=STARTUP)
    assert done.returncode == 0, done.stderr
    assert "--algo {" in done.stdout and ",rlhg,hre," in done.stdout
    assert done.stdout.endswith("exit 0\nheavy []\n"), done.stdout[-500:]
    for command in ([PYTHON, "-m", f"sb3_rlhg.{script}", "--help"], [PYTHON, "-m", f"sb3_rlhg.{script}", "-h"]):
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=STARTUP)
        assert done.returncode == 0 and "rlhg" in done.stdout and not done.stderr


def test_help_is_rl_zoo3s_own_flag_for_flag(monkeypatch: pytest.MonkeyPatch) -> None:
    """The help read from rl-zoo3's source is the one its imported parser prints (with ALGOS as registered)."""
    import rl_zoo3.enjoy
    import rl_zoo3.train

    zoo.register()
    for script, function in (("train", rl_zoo3.train.train), ("enjoy", rl_zoo3.enjoy.enjoy)):
        monkeypatch.setattr(sys, "argv", [f"{script}.py", "--help"])
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed), pytest.raises(SystemExit):
            function()
        assert printed.getvalue() == zoo_parser(script).format_help()


# ------------------------------------------------------------------------------------------ failed runs


def test_a_failed_run_leaves_nothing_it_made(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    argv = ("--algo", "ppo", "--env", "rlhg/Tag-v0", "-conf", tag_config(tmp_path), "-n", 64, "--verbose", 0)
    bad_value = ("--env-kwargs", "partner:'nobody'")  # fails once the run folder is made, building the env
    with pytest.raises(ValueError, match="Unknown partner 'nobody'"):
        run_train(monkeypatch, *argv, "-f", tmp_path / "logs", *bad_value)
    assert not (tmp_path / "logs").exists()
    # folders that were there stay, and so does everything in them
    earlier_run = tmp_path / "old" / "ppo" / f"{TAG}_1"
    earlier_run.mkdir(parents=True)
    with pytest.raises(ValueError, match="Unknown partner 'nobody'"):
        run_train(monkeypatch, *argv, "-f", tmp_path / "old", *bad_value)
    assert [p.relative_to(tmp_path) for p in sorted(tmp_path.glob("old/**"))] == [
        pathlib.Path("old"),
        pathlib.Path("old/ppo"),
        pathlib.Path(f"old/ppo/{TAG}_1"),
    ]
    config = tag_config(tmp_path, "rlhg", pretrained_agent="nowhere.zip", primitive_value_timesteps=64)
    with pytest.raises(FileNotFoundError, match="pretrained_agent 'nowhere.zip'"):
        run_train(monkeypatch, "--algo", "rlhg", "--env", "rlhg/Tag-v0", "-conf", config, "-f", tmp_path / "logs")
    assert not (tmp_path / "logs").exists()


# ------------------------------------------------------------------------------------------ evaluation env kwargs


def test_printed_eval_env_kwargs_are_those_the_evaluation_uses(tmp_path, monkeypatch, capsys) -> None:
    from sb3_rlhg.zoo import callbacks

    betas = []
    original = callbacks.HumanEvalCallback.__init__

    def recording_init(self, eval_env, *args, **kwargs):
        betas.append(eval_env.get_attr("beta"))
        original(self, eval_env, *args, **kwargs)

    monkeypatch.setattr(callbacks.HumanEvalCallback, "__init__", recording_init)
    env_kwargs = {"partner": "expert", "filler": "expert"}
    config = tag_config(tmp_path, beta=0.8, env_kwargs=env_kwargs)
    argv = ("--algo", "ppo", "--env", "rlhg/Tag-v0", "-conf", config, "-n", 64, "-f", tmp_path / "logs", "--verbose", 0)
    run_train(monkeypatch, *argv, "--eval-freq", 64, "--eval-episodes", 1)
    printed = dict(line.split("=", 1) for line in capsys.readouterr().out.splitlines() if "env_kwargs={" in line)
    assert ast.literal_eval(printed["env_kwargs"]) == {"partner": "expert", "filler": "expert", "beta": 0.8}
    # evaluation: human-agent episodes only, with the training observations (the task-gate flag)
    assert ast.literal_eval(printed["eval_env_kwargs"]) == {**env_kwargs, "beta": 1.0, "task_gate": True}
    assert betas == [[1.0]]


def test_evaluation_keeps_the_training_observations_of_an_ungated_env(tmp_path, monkeypatch, capsys) -> None:
    """CoinShare with beta < 1 has no task-gate flag unless asked (unlike the PettingZoo games): neither has its
    human-agent-only evaluation env, or the agent would be evaluated on observations of another shape."""
    entry = {"n_envs": 1, "n_timesteps": 128, "policy": "MlpPolicy", "n_steps": 64, "batch_size": 64, "n_epochs": 1}
    entry["env_kwargs"] = {"beta": 0.8}
    config = tmp_path / "coin_ppo.yml"
    config.write_text(yaml.safe_dump({"rlhg/CoinShare-v0": entry}))
    argv = ("--algo", "ppo", "--env", "rlhg/CoinShare-v0", "-conf", config, "-n", 128, "-f", tmp_path / "logs")
    run_train(monkeypatch, *argv, "--verbose", 0, "--eval-freq", 64, "--eval-episodes", 2)
    printed = dict(line.split("=", 1) for line in capsys.readouterr().out.splitlines() if "env_kwargs={" in line)
    assert ast.literal_eval(printed["eval_env_kwargs"]) == {"beta": 1.0, "task_gate": False}
    assert (tmp_path / "logs" / "ppo" / f"{COIN}_1" / "evaluations.npz").is_file()
