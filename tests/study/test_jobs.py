"""Every study run as a job: ``--list`` prints one resumable command per run, a finished job does nothing when run
again, and the same jobs run as Ray tasks on a local 2-CPU cluster (slow)."""

import json
import pathlib
import shlex
import subprocess
import sys

import pytest

from sb3_rlhg.study import jobs, runs, tradeoff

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
    assert words[1:3] == ["-m", "sb3_rlhg.study.jobs"]
    options = dict(zip(words[3::2], words[4::2], strict=True))
    return jobs.Job(
        int(options["--study"]),
        options["--game"],
        int(options["--seed"]),
        options["--run"],
        pathlib.Path(options["--out"]),
        float(options["--scale"]),
        int(options.get("--eval-episodes", 50)),
    )


def test_the_first_study_lists_one_command_per_run_pretraining_first(tmp_path):
    lines = _listed("study.py", "--games", "Tag", "KAZ", "--seeds", "0", "1", "--ablations-on", "Tag", "--out", str(tmp_path))
    assert lines[0] == "# phase 1 of 2: 4 jobs" and lines[5].startswith("# phase 2 of 2")
    listed = [_parse(line) for line in lines if not line.startswith("#")]
    expected = [
        (game, seed, run.name)
        for game in ("Tag", "KAZ")
        for seed in (0, 1)
        for run in runs.runs_for(game, seed, game == "Tag", game == "Tag")
    ]
    assert sorted((job.game, job.seed, job.run) for job in listed) == sorted(expected)
    assert all(job.run == "ppo_pretrained" for job in listed[:4]) and all(job.run != "ppo_pretrained" for job in listed[4:])
    assert all(job.out == tmp_path and job.study == 1 for job in listed)


def test_the_frontiers_list_the_pi0_evaluation_and_every_frontier_run(tmp_path):
    lines = _listed("study_frontiers.py", "--games", "Tag", "--seeds", "3", "--alphas", "2", "8", "--out", str(tmp_path))
    listed = [_parse(line) for line in lines]
    assert [job.run for job in listed] == ["pi_0"] + [run.name for run in tradeoff.frontier_runs("Tag", 3, (2.0, 8.0))]
    job = listed[-1]
    assert tradeoff.find_frontier_run(job.game, job.seed, job.run) == tradeoff.frontier_runs("Tag", 3, (8.0,))[-1]
    with pytest.raises(ValueError, match="no frontier run 'hre'"):
        tradeoff.find_frontier_run("Tag", 3, "hre")


def test_a_finished_job_does_nothing_when_run_again(tmp_path, monkeypatch):
    job = jobs.Job(2, "Tag", 0, "hre_alpha2", tmp_path)
    run = tradeoff.find_frontier_run("Tag", 0, "hre_alpha2")
    folder = run.folder(tmp_path)
    folder.mkdir(parents=True)
    (folder / "DONE.json").write_text("{}")
    for partner in tradeoff.episodes_per_partner("Tag"):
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

    phases = jobs.first_study_jobs(["Tag"], [0], tmp_path, 0.005, 4, None, None)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert ray.cluster_resources()["CPU"] == 2
        jobs.run_with_ray(phases)
    finally:
        ray.shutdown()
    for job in phases[0] + phases[1]:
        folder = tmp_path / "Tag" / "seed0" / job.run
        done = json.loads((folder / "DONE.json").read_text())
        assert done["command"][1:3] == ["-m", "sb3_rlhg.train"]  # each run stays a zoo CLI run
        for partner in runs.GAMES["Tag"]["eval"]:
            assert len(json.loads((folder / f"eval_{partner}.json").read_text())["task"]) == 4
