"""rl-zoo3's Optuna path for RLHG/HRE: our samplers, beta sampled for the env, several processes on one study."""

import pathlib
import subprocess
import sys

import optuna
import pytest
import yaml

from sb3_rlhg import zoo

ROOT = pathlib.Path(__file__).resolve().parents[2]
PYTHON = sys.executable
STUDY = "spread-hre"


def load_study(storage: pathlib.Path) -> optuna.Study:
    backend = optuna.storages.journal.JournalFileBackend(str(storage))
    return optuna.load_study(study_name=STUDY, storage=optuna.storages.JournalStorage(backend))


def hre_command(storage: pathlib.Path, logs: pathlib.Path) -> list[str]:
    """HRE on Spread from scratch (no pretrained agent), a random filler for the agent-only episodes."""
    command = [PYTHON, "-m", "sb3_rlhg.train", "--algo", "hre", "--env", "rlhg/Spread-v0", "-conf", "zoo_configs/hre.yml"]
    command += ["-f", str(logs), "--num-threads", "1", "--verbose", "0", "--seed", "0"]
    command += ["-params", "n_envs:1", "pretrained_agent:None", "--env-kwargs", "filler:'random'"]
    return command + ["--storage", str(storage), "--study-name", STUDY]


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    """
    Two worker processes, started together, run two trials each of one study in one journal file
    (the second with --n-jobs 2: two trials in threads of one process).
    """
    folder = tmp_path_factory.mktemp("optuna")
    optimize = ["-optimize", "--n-trials", "2", "-n", "256", "--n-evaluations", "1"]
    optimize += ["--eval-episodes", "2", "--sampler", "random", "--pruner", "none", "--no-optim-plots"]
    workers = [
        subprocess.Popen(
            [*hre_command(folder / "study.log", folder / f"logs{i}"), *optimize, "--n-jobs", str(i + 1)],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for i in range(2)
    ]
    for worker in workers:
        out, err = worker.communicate(timeout=300)
        assert worker.returncode == 0, err[-3000:]
        assert "Number of finished trials" in out
    return folder


@pytest.mark.trains
def test_two_workers_share_one_journal_study(study_dir: pathlib.Path) -> None:
    trials = load_study(study_dir / "study.log").get_trials(states=[optuna.trial.TrialState.COMPLETE])
    # each worker ran its own --n-trials 2 against the shared study: 4 trials means both contributed
    assert len(trials) == 4
    assert sorted(t.number for t in trials) == [0, 1, 2, 3]
    for i in range(2):  # and each worker wrote rl-zoo3's report
        assert len(list((study_dir / f"logs{i}" / "hre").glob("report_rlhg-Spread-v0_2-trials-256-random-none_*.csv"))) == 1
    for trial in trials:
        assert {"alpha", "human_learning_rate", "beta", "learning_rate", "n_steps_pow"} <= set(trial.params)
        assert "human_advantage" not in trial.params  # HRE's is fixed
        assert 0.5 <= trial.params["beta"] <= 1.0


def test_trial_zero_can_be_loaded(study_dir: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``--trial-id 0`` trains with trial 0's hyperparameters (rl-zoo3 alone ignores 0), beta going to the env."""
    trial = load_study(study_dir / "study.log").trials[0]
    command = hre_command(study_dir / "study.log", study_dir / "train")[3:]
    command = [arg.replace("zoo_configs/", str(ROOT / "zoo_configs") + "/") for arg in command]
    monkeypatch.setattr(sys, "argv", ["sb3_rlhg.train", *command, "--trial-id", "0", "-n", "64", "--eval-freq", "-1"])
    zoo.train()
    config = yaml.safe_load((study_dir / "train" / "hre" / "rlhg-Spread-v0_1" / "rlhg-Spread-v0" / "config.yml").read_text())
    assert config["alpha"] == pytest.approx(trial.params["alpha"])
    assert config["n_steps"] == 2 ** trial.params["n_steps_pow"]
    assert config["env_kwargs"]["beta"] == pytest.approx(trial.params["beta"])
    assert "beta" not in config
