"""The frontiers' budget runs: HRE and RLHG gain at each task retention, trained like the fixed-alpha runs with
task_retention instead of alpha, listed as jobs, summarised against pi_0 and beside the fixed-alpha frontiers'
matched ratios (``results/budget.json``); and a tiny study (Tag, seed 0, a few hundred steps) run as jobs."""

import dataclasses
import datetime
import json
import pathlib
import shlex
import subprocess
import sys

import numpy as np
import pytest

from sb3_rlhg.study import jobs, runs
from sb3_rlhg.study.frontiers import budget, cli, plan, summary
from sb3_rlhg.study.stats import ratios_to_reference

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_a_budget_run_is_a_fixed_alpha_run_with_task_retention_instead_of_alpha(tmp_path):
    hre, hre_90, gain, gain_90 = plan.budget_runs("Tag", 2)
    assert [run.name for run in (hre, hre_90, gain, gain_90)] == [
        "hre_retention0.95",
        "hre_retention0.9",
        "rlhg_gain_retention0.95",
        "rlhg_gain_retention0.9",
    ]
    fixed = {run.method: run for run in plan.frontier_runs("Tag", 2, (2.0,))}
    for run in (hre, gain):
        assert run.alpha is None and run.task_retention == 0.95 and run.seed == 2
        command, like = runs.command(run, tmp_path, 1.0), runs.command(fixed[run.method], tmp_path, 1.0)
        params = command[command.index("-params") + 1 :]
        assert "task_retention:0.95" in params and not any(p.startswith("alpha:") for p in params)
        # everything else as the fixed-alpha run: same algo, YAML, steps, seed, pi_0, Stage I, partner
        assert [w for w in command if w != "task_retention:0.95"] == [
            w.replace(str(fixed[run.method].folder(tmp_path)), str(run.folder(tmp_path))) for w in like if w != "alpha:2.0"
        ]
    assert "human_advantage:'gain'" in runs.command(gain, tmp_path, 1.0)
    only = plan.budget_runs("Tag", 0, (0.9,), ("rlhg_positive_gain", "hre"))  # positive_gain has no budget run
    assert only == [dataclasses.replace(hre_90, seed=0)]


def test_the_budget_runs_are_listed_as_jobs_beside_the_frontier(tmp_path):
    result = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "study_frontiers.py"), "--games", "Tag", "--seeds", "1", "--alphas", "2"]
        + ["--methods", "hre", "rlhg_gain", "--retentions", "0.95", "0.9", "--out", str(tmp_path), "--list"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    listed = [jobs.Job.from_json(shlex.split(line)[3]) for line in result.stdout.strip().splitlines()]
    expected = [plan.pi0_run("Tag"), *plan.frontier_runs("Tag", 1, (2.0,), ("hre", "rlhg_gain")), *plan.budget_runs("Tag", 1)]
    assert [job.run for job in listed] == expected
    assert [job.run.name for job in listed[-4:]] == [
        "hre_retention0.95",
        "hre_retention0.9",
        "rlhg_gain_retention0.95",
        "rlhg_gain_retention0.9",
    ]
    assert {job.eval_seed for job in listed} == {plan.EVAL_SEED} and listed[-1].evaluations["novice"] == 200


def _frontiers_cli(*args):
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "study_frontiers.py"), *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )


def test_steps_lengthen_every_trained_run_and_nothing_else(tmp_path):
    result = _frontiers_cli(
        "--games",
        "Tag",
        "--seeds",
        "2",
        "--alphas",
        "--retentions",
        "0.95",
        "--steps",
        "120000",
        "--out",
        str(tmp_path),
        "--list",
    )
    assert result.returncode == 0, result.stderr[-2000:]
    listed = [jobs.Job.from_json(shlex.split(line)[3]).run for line in result.stdout.strip().splitlines()]
    study = [plan.pi0_run("Tag"), *plan.frontier_runs("Tag", 2, ()), *plan.budget_runs("Tag", 2, (0.95,))]
    assert listed == [run if run.steps == 0 else dataclasses.replace(run, steps=120_000) for run in study]
    assert [run.steps for run in listed] == [0, 120_000, 120_000, 120_000] and study[1].steps == 60_000
    command = runs.command(listed[-1], tmp_path, 1.0)
    assert command[command.index("-n") + 1] == "120000" and "primitive_value_timesteps:30000" in command, (
        "Stage I as the study's"
    )


def test_partner_trains_every_run_with_it_and_keeps_the_rest_of_the_yaml(tmp_path):
    result = _frontiers_cli(
        "--games",
        "Overcooked-asymmetric_advantages",
        "--seeds",
        "1",
        "--alphas",
        "2",
        "--methods",
        "rlhg_gain",
        "--retentions",
        "0.95",
        "--partner",
        "bc_pool",
        "--out",
        str(tmp_path),
        "--list",
    )
    assert result.returncode == 0, result.stderr[-2000:]
    listed = [jobs.Job.from_json(shlex.split(line)[3]).run for line in result.stdout.strip().splitlines()]
    game = "Overcooked-asymmetric_advantages"
    study = [
        plan.pi0_run(game),
        *plan.frontier_runs(game, 1, (2.0,), ("rlhg_gain",)),
        *plan.budget_runs(game, 1, (0.95,), ("rlhg_gain",)),
    ]
    assert [dataclasses.replace(run, env_kwargs={}) for run in listed] == study  # nothing else changed
    assert listed[0].env_kwargs == {}  # pi_0 is evaluated as committed
    yaml_kwargs = {"reward_shaping": 1.0, "random_seats": True}
    assert listed[1].env_kwargs == {**yaml_kwargs, "partner": "bc_pool"}  # PPO continued: its YAML has no filler
    for run in listed[2:]:
        assert run.env_kwargs == {**yaml_kwargs, "partner": "bc_pool", "filler": "bc_pool"}
        command = runs.command(run, tmp_path, 1.0)
        assert command[command.index("--env-kwargs") + 1 :][:4] == [
            "partner:'bc_pool'",
            "reward_shaping:1.0",
            "random_seats:True",
            "filler:'bc_pool'",
        ]


def test_a_partner_a_game_has_not_is_a_clear_error(tmp_path):
    result = _frontiers_cli("--games", "Tag", "--partner", "bc_pool", "--out", str(tmp_path), "--list")
    assert result.returncode == 1 and "--partner 'bc_pool' does not fit Tag" in result.stderr
    assert "novice" in result.stderr  # the game's own error names what it has


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--steps", "0", "--list"], "--steps must be a positive number"),
        (["--steps", "9000", "--publish"], "with --publish"),
        (["--partner", "bc_pool", "--publish"], "the published runs train with the YAML's partners"),
    ],
)
def test_bad_steps_are_a_clear_error(args, message):
    result = _frontiers_cli("--games", "Tag", *args)
    assert result.returncode == 2 and message in result.stderr


def test_ratios_to_a_reference_with_bootstrap_cis():
    rng = np.random.default_rng(0)
    agent = [np.column_stack([rng.normal(19.0, 1.0, 200), rng.normal(6.0, 1.0, 200)]) for _ in range(3)]
    reference = [np.column_stack([rng.normal(20.0, 1.0, 200), rng.normal(4.0, 1.0, 200)])]
    result = ratios_to_reference(agent, reference, reps=300)
    assert result["task_retention"] == pytest.approx(0.95, abs=0.01) and result["human_ratio"] == pytest.approx(1.5, abs=0.05)
    for key in ("task_retention", "human_ratio"):
        low, high = result[f"{key}_ci"]
        assert low < result[key] < high and high - low < 0.2


def _write(folder, task, human, seconds=None):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "eval_novice.json").write_text(json.dumps({"task": list(task), "human": list(human)}))
    if seconds is not None:
        (folder / runs.RUN_RECORD).write_text(json.dumps({"seconds": seconds}))


def _known_study(out):
    """pi_0 plays (20, 4) and PPO continued (20, 4); each fixed alpha costs 1 task and gives 1 human (alpha 1: 19, 5;
    alpha 2: 18, 6); the budget runs hold 19 (0.95) with human 5.5, and 18 (0.9) with human 6.5."""
    planned = plan.plan(["Tag"], [0, 1], (1.0, 2.0), ("hre", "rlhg_gain"), plan.RETENTIONS)
    for run in planned:
        n = np.ones(40)
        if run.method == "pi_0":
            _write(run.folder(out), 20 * n, 4 * n)
        elif run.task_retention is not None:
            _write(run.folder(out), 20 * run.task_retention * n, (5.5 if run.task_retention == 0.95 else 6.5) * n, 30)
        else:
            alpha = run.alpha or 0.0
            _write(run.folder(out), (20 - alpha) * n, (4 + alpha) * n, 20)
    return planned


def test_budget_summary_of_known_evaluations(tmp_path):
    planned = _known_study(tmp_path)
    frontiers = summary.frontier_summary(tmp_path, planned, reps=100)
    section = frontiers["games"]["Tag"]["novice"]
    assert section["matched_retention"]["hre"]["alphas"] == [1.0, 2.0]  # the budget runs are not on the frontier
    assert "hre_retention0.95" in section["points"] and "rlhg_gain_alpha2" in section["improvement_over_hre"]
    tag = budget.budget_summary(tmp_path, planned, frontiers, reps=100)["games"]["Tag"]
    assert set(tag["budget"]) == set(tag["matched"]) == {"hre", "rlhg"}
    entry = tag["budget"]["rlhg"]
    assert set(entry) >= {"task_retention", "task_retention_ci", "human_ratio", "human_ratio_ci", "seeds", "train_seconds"}
    assert entry["target"] == 0.95 and entry["task_retention"] == pytest.approx(0.95)
    assert entry["human_ratio"] == pytest.approx(5.5 / 4) and entry["task_retention_ci"] == pytest.approx([0.95, 0.95])
    assert entry["seeds"] == [0, 1] and entry["train_seconds"] == 60
    assert entry["vs_ppo_continued"]["human_ratio"] == pytest.approx(5.5 / 4)
    assert tag["budget_targets"]["hre"]["0.9"]["human_ratio"] == pytest.approx(6.5 / 4)
    # 95 % of PPO continued's 20 is 19 = alpha 1: human 5 over 4
    matched = tag["matched"]["hre"]
    assert matched["human_ratio"] == pytest.approx(1.25) and matched["alphas"] == [1.0, 2.0] and matched["seeds"] == [0, 1]
    assert matched["train_seconds"] == 6 * 20  # PPO continued and two alphas, two seeds
    assert tag["train_seconds"]["rlhg"] == {"sweep": 120, "budget": 60, "budget_over_sweep": 0.5}
    # an alpha listed for another game's sweep and never run on this one is no part of this one's compute
    wider = plan.plan(["Tag"], [0, 1], (1.0, 2.0, 32.0), ("hre", "rlhg_gain"), plan.RETENTIONS)
    wider_frontiers = summary.frontier_summary(tmp_path, wider, reps=50)
    assert (
        budget.budget_summary(tmp_path, wider, wider_frontiers, reps=50)["games"]["Tag"]["train_seconds"]
        == tag["train_seconds"]
    )
    text = budget.page({"machine": frontiers["machine"], "games": {"Tag": tag}})
    assert "| rlhg | 0.95 | 2 | 0.950 [0.950, 0.950] | 1.375 [1.375, 1.375] | 0.950, 1.375 | 60 |" in text
    assert "| hre | 1, 2 | 2 | 1.250 [1.250, 1.250] | 120 | 0.50 |" in text and "(../discussion/budget.md)" in text

    assert tag["partners"] == {}  # no other partner evaluated
    # the held-out sluggish novice, on the same runs: half the human's returns
    for run in planned:
        record = json.loads((run.folder(tmp_path) / "eval_novice.json").read_text())
        record["human"] = [h / 2 for h in record["human"]]
        (run.folder(tmp_path) / "eval_sluggish.json").write_text(json.dumps(record))
    frontiers = summary.frontier_summary(tmp_path, planned, reps=100)
    full = budget.budget_summary(tmp_path, planned, frontiers, reps=100)["games"]["Tag"]
    sluggish = full["partners"]["sluggish"]
    assert set(full["partners"]) == {"sluggish"} and sluggish["budget"]["rlhg"]["human_ratio"] == pytest.approx(5.5 / 4)
    assert sluggish["matched"]["hre"]["human_ratio"] == pytest.approx(1.25) and "figure" not in sluggish
    text = budget.page({"machine": frontiers["machine"], "games": {"Tag": full}})
    assert "### Tag with sluggish (the same agents, a partner never trained with)" in text
    assert text.count("| rlhg | 0.95 | 2 | 0.950 [0.950, 0.950] | 1.375 [1.375, 1.375] | 0.950, 1.375 | 60 |") == 2
    for run in planned:
        (run.folder(tmp_path) / "eval_sluggish.json").unlink()

    # a run not trained yet: no compute figure rather than a partial sum
    (planned[-1].folder(tmp_path) / runs.RUN_RECORD).unlink()
    tag = budget.budget_summary(tmp_path, planned, frontiers, reps=50)["games"]["Tag"]
    assert tag["budget_targets"]["rlhg"]["0.9"]["train_seconds"] is None
    assert tag["budget"]["rlhg"]["train_seconds"] == 60


def test_the_cli_summary_writes_the_budget_beside_the_frontiers(tmp_path, capsys):
    _known_study(tmp_path)
    args = ["--games", "Tag", "--seeds", "0", "1", "--alphas", "1", "2", "--methods", "hre", "rlhg_gain"]
    cli.main([*args, "--retentions", "0.95", "0.9", "--out", str(tmp_path), "--summarize-only"])
    written = json.loads((tmp_path / "budget.json").read_text())
    assert written["games"]["Tag"]["budget"]["hre"]["human_ratio"] == pytest.approx(5.5 / 4)
    assert written["games"]["Tag"]["matched"]["rlhg"]["human_ratio"] == pytest.approx(1.25)
    assert (tmp_path / "budget.md").read_text().startswith("# Human enhancement under a task budget")
    assert "budget.json" in capsys.readouterr().out
    (tmp_path / "budget.json").unlink()
    cli.main([*args, "--out", str(tmp_path), "--summarize-only"])  # no budget runs planned: no budget summary
    assert not (tmp_path / "budget.json").exists() and (tmp_path / "frontiers.json").exists()


@pytest.mark.slow
def test_a_tiny_budget_study_as_jobs(tmp_path, monkeypatch):
    """pi_0, PPO continued, HRE at alpha 1 and both budget methods at 0.95, 300 steps each, run as workers get them;
    the budget runs' controllers log alpha and the summary has the budget beside the matched ratio."""
    monkeypatch.setitem(plan.FRONTIER_GAMES, "Tag", {**plan.FRONTIER_GAMES["Tag"], "episodes": 12, "heldout_episodes": 4})
    planned = plan.plan(["Tag"], [0], (1.0,), ("hre", "rlhg_gain"), (0.95,))
    planned = [run for run in planned if not (run.method == "rlhg_gain" and run.task_retention is None)]
    assert [run.name for run in planned] == [
        "pi_0",
        "ppo_continued",
        "hre_alpha1",
        "hre_retention0.95",
        "rlhg_gain_retention0.95",
    ]
    (phase,) = plan.jobs(planned, tmp_path, scale=0.005)
    for job in phase:
        jobs.run_job(jobs.Job.from_json(job.to_json()))
    for run in planned[3:]:
        record = runs.finished(run.folder(tmp_path))
        assert "task_retention:0.95" in record["command"] and record["seconds"] >= 0
        _, params = runs.trained_with(run.folder(tmp_path))
        assert params["task_retention"] == 0.95 and "alpha" not in params
        progress = next(run.folder(tmp_path).rglob("progress.csv")).read_text().splitlines()
        logged = progress[0].split(",")
        assert {"human/alpha", "human/task_reference", "human/task_measurement_weight"} <= set(logged), logged
    frontiers = summary.frontier_summary(tmp_path, planned, reps=50)
    tag = budget.budget_summary(tmp_path, planned, frontiers, reps=50)["games"]["Tag"]
    assert set(tag["budget"]) == {"hre", "rlhg"} and set(tag["matched"]) == {"hre"}
    for entry in tag["budget"].values():
        assert entry["seeds"] == [0] and entry["task_retention"] > 0 and entry["train_seconds"] >= 0
    assert tag["train_seconds"]["hre"]["sweep"] is not None


def test_the_budget_page_shows_the_sweeps_points_and_its_figure(tmp_path):
    planned = _known_study(tmp_path)
    frontiers = summary.frontier_summary(tmp_path, planned, reps=50)
    tag = budget.budget_summary(tmp_path, planned, frontiers, reps=50)["games"]["Tag"]
    assert list(tag["points"]) == ["ppo_continued", "hre_alpha1", "hre_alpha2", "rlhg_gain_alpha1", "rlhg_gain_alpha2"]
    text = budget.page({"machine": frontiers["machine"], "games": {"Tag": tag}})
    assert "| hre_alpha2 | 2 | 18.000 [18.000, 18.000] | 6.000 [6.000, 6.000] | 0.900 | 1.500 |" in text
    assert "![Tag: the frontiers and the budget runs](images/budget_Tag.png)" in text
    assert [path.name for path in budget.figures(tmp_path, {"games": {"Tag": tag}})] == ["budget_Tag.png"]
    assert "How the agents play" not in text  # no behaviour files asked for


def test_the_budget_page_shows_the_behaviour_of_the_budget_runs_beside_the_sweep(tmp_path):
    planned = _known_study(tmp_path / "out")
    frontiers = summary.frontier_summary(tmp_path / "out", planned, reps=50)
    tag = budget.budget_summary(tmp_path / "out", planned, frontiers, reps=50)["games"]["Tag"]
    command = "scripts/diagnose_behaviour.py --game Tag --runs runs/budget --retentions 0.95"
    agents = {"pi_0": {"team_soups_per_episode": 8.0}, "hre_retention0.95": {"team_soups_per_episode": 7.5, "seeds": 5}}
    record = {"game": "Tag", "partner": "novice", "steps_per_env": 400, "agents": agents, "command": command}
    (tmp_path / "behaviour_budget_Tag.json").write_text(json.dumps(record))
    (tmp_path / "behaviour_budget_KAZ.json").write_text(json.dumps({**record, "game": "KAZ"}))  # a game not summarised
    idle = {"teammate": "idle", "partner": "novice", "episodes": 50, "task_mean": 3.0, "human_mean": 3.0}
    (tmp_path / "headroom_Tag.json").write_text(json.dumps({"game": "Tag", "teammates": [idle]}))
    text = budget.page({"machine": frontiers["machine"], "games": {"Tag": tag}}, tmp_path)
    assert "| idle | 50 | 3.00 | 3.00 | 0.750 |" in text  # PPO continued leaves the human 4
    assert "## How the agents play: Tag with novice" in text and "How the agents play: KAZ" not in text
    assert f"`{command}`, 400 steps in each of 4 envs" in text
    assert "| hre_retention0.95 | 5 | 7.500 |" in text and "| pi_0 | 1 | 8.000 |" in text


def test_publish_budget_writes_the_budget_alone(tmp_path, monkeypatch):
    out, root = tmp_path / "out", tmp_path / "root"
    _known_study(out)
    monkeypatch.setattr(cli, "ROOT", root)
    args = ["--games", "Tag", "--seeds", "0", "1", "--alphas", "1", "2", "--methods", "hre", "rlhg_gain"]
    cli.main([*args, "--retentions", "0.95", "0.9", "--out", str(out), "--summarize-only", "--publish", "budget"])
    written = sorted(str(path.relative_to(root)) for path in root.rglob("*") if path.is_file())
    assert written == ["docs/results/budget.md", "docs/results/images/budget_Tag.png", "results/budget.json"]
    with pytest.raises(SystemExit):  # no budget runs to publish
        cli.main([*args, "--out", str(out), "--summarize-only", "--publish", "budget"])


def test_publishing_some_games_keeps_the_published_entries_of_the_others(tmp_path, monkeypatch, capsys):
    out, root = tmp_path / "out", tmp_path / "root"
    _known_study(out)
    monkeypatch.setattr(cli, "ROOT", root)
    (root / "results").mkdir(parents=True)
    machine = {"platform": "Linux", "python": "3.11.7", "cpu": "AMD EPYC", "cores": 2, "torch_threads": 1}
    machine.update(machine_cores=2, load_average=[1.0, 1.0, 1.0])
    earlier = {"headline_partner": "H_proxy", "budget": {}, "budget_targets": {}, "matched": {}, "train_seconds": {}}
    stale_tag = {**earlier, "headline_partner": "stale"}
    published = {"machine": machine, "games": {"Overcooked-random3": earlier, "Tag": stale_tag}}
    (root / "results" / "budget.json").write_text(json.dumps(published))
    args = ["--games", "Tag", "--seeds", "0", "1", "--alphas", "1", "2", "--methods", "hre", "rlhg_gain"]
    cli.main([*args, "--retentions", "0.95", "--out", str(out), "--summarize-only", "--publish", "budget"])
    assert "kept the published entries of Overcooked-random3" in capsys.readouterr().out
    written = json.loads((root / "results" / "budget.json").read_text())
    assert list(written["games"]) == ["Overcooked-random3", "Tag"], "the published order"
    assert written["games"]["Overcooked-random3"] == {"machine": machine, **earlier}
    tag = written["games"]["Tag"]
    assert tag["headline_partner"] == "novice" and "machine" not in tag, "a game summarized again is replaced"
    assert tag["summarized"] == datetime.date.today().isoformat()
    text = (root / "docs" / "results" / "budget.md").read_text()
    assert "## Overcooked-random3 with H_proxy\n\nKept from an earlier publication; machine: " in text
    assert f"## Tag with novice\n\nSummarized on {tag['summarized']}." in text


def test_budget_runs_summarized_without_their_sweep_keep_the_published_sweep(tmp_path, monkeypatch):
    out, root = tmp_path / "out", tmp_path / "root"
    _known_study(out)
    monkeypatch.setattr(cli, "ROOT", root)
    args = ["--games", "Tag", "--seeds", "0", "1", "--methods", "hre", "rlhg_gain", "--retentions", "0.95", "0.9"]
    publish = ["--out", str(out), "--summarize-only", "--publish", "budget"]
    cli.main([*args, "--alphas", "1", "2", *publish])
    first = json.loads((root / "results" / "budget.json").read_text())["games"]["Tag"]
    figure = root / "docs" / "results" / "images" / "budget_Tag.png"
    figure.unlink()
    cli.main([*args, "--alphas", *publish])  # the budget runs, pi_0 and PPO continued alone
    assert figure.exists(), "drawn from the published sweep"
    again = json.loads((root / "results" / "budget.json").read_text())["games"]["Tag"]
    assert again["matched"] == first["matched"] and again["points"] == first["points"]
    assert again["train_seconds"]["rlhg"] == {"sweep": 120, "budget": 60, "budget_over_sweep": 0.5}
    assert again["sweep_published"]["summarized"] == first["summarized"]
    assert again["budget"] == first["budget"], "the budget runs are the summary's own"
    text = (root / "docs" / "results" / "budget.md").read_text()
    assert f"is the one published earlier, summarized on {first['summarized']}; machine: " in text
    # summarized with its sweep, a game's entry is its own again
    cli.main([*args, "--alphas", "1", "2", *publish])
    assert "sweep_published" not in json.loads((root / "results" / "budget.json").read_text())["games"]["Tag"]


def test_publishing_one_game_keeps_another_that_took_a_published_sweep(tmp_path, monkeypatch):
    """A kept entry with ``sweep_published`` has no points in this summary: its published figure is left as it is."""
    out, root = tmp_path / "out", tmp_path / "root"
    _known_study(out)
    monkeypatch.setattr(cli, "ROOT", root)
    args = ["--games", "Tag", "--seeds", "0", "1", "--methods", "hre", "rlhg_gain", "--retentions", "0.95"]
    publish = ["--out", str(out), "--summarize-only", "--publish", "budget"]
    cli.main([*args, "--alphas", "1", "2", *publish])
    path = root / "results" / "budget.json"
    published = json.loads(path.read_text())
    other = {**published["games"]["Tag"], "sweep_published": {"summarized": "2026-12-22", "machine": published["machine"]}}
    published["games"] = {"Overcooked-random3": other, **published["games"]}
    path.write_text(json.dumps(published))
    kept_figure = root / "docs" / "results" / "images" / "budget_Overcooked-random3.png"
    kept_figure.write_bytes(b"the published figure")
    cli.main([*args, "--alphas", *publish])
    written = json.loads(path.read_text())["games"]
    assert list(written) == ["Overcooked-random3", "Tag"] and written["Overcooked-random3"]["sweep_published"]
    assert kept_figure.read_bytes() == b"the published figure"
    assert (root / "docs" / "results" / "images" / "budget_Tag.png").exists()
