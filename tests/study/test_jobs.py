"""Every study run as a job: each study's ``--list`` prints one resumable command per run that carries the run
itself, a job records its run's resolved config and model and evaluates that model, a finished job does nothing when
run again, and the same jobs run as Ray tasks on a local 2-CPU cluster (slow)."""

import json
import pathlib
import shlex
import subprocess
import sys

import pytest
import yaml

from sb3_rlhg.study import jobs, runs
from sb3_rlhg.study.first import plan as first_plan
from sb3_rlhg.study.frontiers import plan as frontier_plan
from sb3_rlhg.study.memory import plan as memory_plan

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _listed(script: str, *args: str) -> list[str]:
    result = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / script), *args, "--list"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout.strip().splitlines()


def _parse(line: str) -> jobs.Job:
    words = shlex.split(line)
    assert words[1:3] == ["-m", "sb3_rlhg.study.jobs"] and len(words) == 4
    return jobs.Job.from_json(words[3])


def test_the_first_study_lists_one_command_per_run_pretraining_first(tmp_path):
    lines = _listed("study.py", "--games", "Tag", "KAZ", "--seeds", "0", "1", "--ablations-on", "Tag", "--out", str(tmp_path))
    assert lines[0] == "# phase 1 of 2: 4 jobs" and lines[5].startswith("# phase 2 of 2")
    listed = [_parse(line) for line in lines if not line.startswith("#")]
    expected = [
        run
        for game in ("Tag", "KAZ")
        for seed in (0, 1)
        for run in first_plan.runs_for(game, seed, game == "Tag", game == "Tag")
    ]
    assert sorted(job.run.name for job in listed) == sorted(run.name for run in expected)
    assert all(job.run in expected for job in listed)
    assert all(job.run.name == "ppo_pretrained" for job in listed[:4]) and all(
        job.run.start == "ppo_pretrained" for job in listed[4:]
    )
    assert all(job.out == tmp_path and job.evaluations == {"novice": 50, "expert": 50} for job in listed)
    ablation = next(job.run for job in listed if job.run.name == "rlhg_alpha4")
    assert (ablation.method, ablation.alpha, ablation.seed) == ("rlhg", 4.0, 0)


def test_the_frontiers_list_the_pi0_evaluation_and_every_frontier_run(tmp_path):
    lines = _listed("study_frontiers.py", "--games", "Tag", "--seeds", "3", "--alphas", "2", "8", "--out", str(tmp_path))
    listed = [_parse(line) for line in lines]
    assert [job.run for job in listed] == [frontier_plan.pi0_run("Tag"), *frontier_plan.frontier_runs("Tag", 3, (2.0, 8.0))]
    assert listed[-1].run.alpha == 8.0 and listed[-1].run.method == "rlhg_positive_gain" and listed[-1].run.seed == 3
    assert {job.eval_seed for job in listed} == {frontier_plan.EVAL_SEED}


def test_the_memory_study_lists_its_jobs_too(tmp_path):
    lines = _listed("study_memory.py", "--families", "lstm", "--seeds", "0", "--alphas", "2", "4", "--out", str(tmp_path))
    listed = [_parse(line) for line in lines]
    names = [job.run.name for job in listed]
    assert names == ["lstm_pi_0", "lstm_ppo_continued", "lstm_hre", "lstm_rlhg", "lstm_hre_alpha4", "lstm_rlhg_alpha4"]
    assert listed[0].eval_seed == memory_plan.PI0_EVAL_SEED and listed[1].eval_seed is None  # 10_000 + seed
    assert listed[-1].run.algo == "rlhg_lstm" and listed[-1].run.alpha == 4.0
    assert all(job.evaluations == {"novice": 200} for job in listed)


def test_one_name_for_every_study():
    run = runs.Run("Tag", "rlhg_gain", "rlhg", 0, alpha=0.5)
    assert run.name == "rlhg_gain_alpha0.5" and runs.Run("Tag", "ppo_continued", "ppo", 0).name == "ppo_continued"
    memory = runs.Run("TagFlicker", "hre", "hre_lstm", 0, family="lstm", reference_alpha=2.0)
    assert [memory.__class__(**{**memory.to_dict(), "alpha": a}).name for a in (2.0, 8.0)] == ["lstm_hre", "lstm_hre_alpha8"]
    assert runs.Run("Tag", "rlhg", "rlhg", 0, variant="beta1").name == "rlhg_beta1"
    assert runs.Run.from_dict(json.loads(json.dumps(run.to_dict()))) == run
    assert run.task_retention is None  # the budget to come


def _fake_zoo(run_dir: str):
    """A command that leaves what rl-zoo3 leaves: config.yml in <save_path>/<env>/ and <env>.zip beside it."""
    script = (
        "import pathlib, sys; save = pathlib.Path(sys.argv[1]); (save / 'rlhg-Tag-v0').mkdir(parents=True); "
        "(save / 'rlhg-Tag-v0' / 'config.yml').write_text('alpha: 3.0\\nenv_kwargs:\\n  partner: novice\\nn_envs: 4\\n'); "
        "(save / 'rlhg-Tag-v0.zip').write_text('model')"
    )
    return [sys.executable, "-c", script, run_dir]


def test_a_job_records_the_zoo_config_and_model_and_evaluates_that_model(tmp_path, monkeypatch):
    run = runs.Run("Tag", "hre", "hre", 0, alpha=3.0)
    folder = run.folder(tmp_path)
    # a second zoo run in the folder would be _2: the path is read from what the zoo wrote, not predicted
    monkeypatch.setattr(runs, "command", lambda run, out, scale: _fake_zoo(str(folder / "hre" / "rlhg-Tag-v0_2")))
    evaluated = []
    monkeypatch.setattr(runs, "evaluate_zip", lambda zip_path, *args: evaluated.append((zip_path, args[2], args[3], args[5])))
    jobs.run_job(jobs.Job(run, tmp_path, {"novice": 7}, eval_seed=123))
    record = runs.finished(folder)
    assert record["run"] == run and record["model"] == folder / "hre" / "rlhg-Tag-v0_2" / "rlhg-Tag-v0.zip"
    assert yaml.safe_load(record["config"].read_text())["alpha"] == 3.0 and record["machine"]["cores"] >= 1
    # the training's threads (the zoo command's), not those of the process that started it
    assert record["machine"]["torch_threads"] == runs.TRAIN_TORCH_THREADS == 1
    assert runs.trained_with(folder) == ({"partner": "novice"}, {"alpha": 3.0})
    assert evaluated == [(record["model"], "novice", 7, 123)]


def test_a_continuation_starts_from_the_model_its_start_run_recorded(tmp_path):
    pretrained = runs.Run("Tag", "ppo_pretrained", "ppo", 2)
    pretrained.folder(tmp_path).mkdir(parents=True)
    somewhere = tmp_path / "elsewhere.zip"
    (pretrained.folder(tmp_path) / runs.RUN_RECORD).write_text(
        json.dumps({"run": pretrained.to_dict(), "model": str(somewhere)})
    )
    continued = runs.Run("Tag", "rlhg", "rlhg", 2, start="ppo_pretrained")
    command = runs.command(continued, tmp_path, 1.0)
    assert f"pretrained_agent:'{somewhere}'" in command and "-i" not in command
    with pytest.raises(FileNotFoundError, match="not a finished run"):
        runs.command(runs.Run("Tag", "hre", "hre", 3, start="ppo_pretrained"), tmp_path, 1.0)


def test_a_finished_job_does_nothing_when_run_again(tmp_path, monkeypatch):
    (run,) = [run for run in frontier_plan.frontier_runs("Tag", 0, (2.0,), ("hre",)) if run.method == "hre"]
    job = jobs.Job(run, tmp_path, frontier_plan.episodes_per_partner("Tag"), frontier_plan.EVAL_SEED)
    folder = run.folder(tmp_path)
    folder.mkdir(parents=True)
    (folder / runs.RUN_RECORD).write_text(json.dumps({"run": run.to_dict(), "model": "model.zip"}))
    for partner in job.evaluations:
        (folder / f"eval_{partner}.json").write_text(json.dumps({"task": [1.0], "human": [2.0]}))

    def no_subprocess(*args, **kwargs):
        raise AssertionError(f"a finished job started {args}")

    from sb3_rlhg import HRE

    monkeypatch.setattr(runs.subprocess, "run", no_subprocess)  # training
    monkeypatch.setattr(HRE, "load", classmethod(no_subprocess))  # evaluating
    jobs.run_job(job)  # neither trains nor evaluates
    (folder / "eval_erratic.json").unlink()
    with pytest.raises(AssertionError, match="a finished job started"):
        jobs.run_job(job)  # the missing evaluation is done, and only that


@pytest.mark.slow
def test_the_first_study_runs_on_a_local_two_cpu_ray_cluster(tmp_path):
    import ray

    phases = first_plan.jobs(first_plan.plan(["Tag"], [0], None, None), tmp_path, 0.005, 4)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert ray.cluster_resources()["CPU"] == 2
        jobs.run_with_ray(phases)
    finally:
        ray.shutdown()
    for job in phases[0] + phases[1]:
        record = runs.finished(job.run.folder(tmp_path))
        assert record["command"][1:3] == ["-m", "sb3_rlhg.train"]  # each run stays a zoo CLI run
        for partner in runs.GAMES["Tag"]["eval"]:
            assert len(json.loads((job.run.folder(tmp_path) / f"eval_{partner}.json").read_text())["task"]) == 4
