"""Study v2's runs and summary: every continuation starts from the committed pi_0 the same way; the summary of
evaluation files with known contents."""

import json
import sys

import numpy as np
import pytest

from sb3_rlhg.study import frontier, pretrain, runs, tradeoff


def test_every_frontier_run_starts_from_the_committed_pi0_for_the_same_steps(tmp_path):
    frontier_runs = tradeoff.frontier_runs("Tag", 3)
    assert [run.name for run in frontier_runs][:2] == ["ppo_continued", "hre_alpha0.5"]
    assert len(frontier_runs) == 1 + len(frontier.METHODS) * len(frontier.ALPHAS)
    pi0 = str(tradeoff.pretrained_zip("Tag"))
    steps = set()
    for run in frontier_runs:
        command = runs.command(run, tmp_path, scale=1.0)
        steps.add(command[command.index("-n") + 1])
        if run.algo == "ppo":
            assert command[command.index("-i") + 1] == pi0
        else:
            assert f"pretrained_agent:'{pi0}'" in command and f"alpha:{run.params['alpha']!r}" in command
    assert len(steps) == 1  # the same budget for every continuation


def test_plateau_criterion():
    steps = np.arange(1, 17) * 1000
    rising = np.linspace(1.0, 20.0, 16)
    flat = np.concatenate([np.linspace(1.0, 20.0, 8), np.full(8, 20.0)])
    assert not pretrain.plateau(steps, rising)["plateaued"]
    check = pretrain.plateau(steps, flat)
    assert check["plateaued"] and check["relative_gain"] == 0.0 and check["window_steps"] == [9000, 13000, 16000]
    with pytest.raises(ValueError, match="at least 8 evaluations"):
        pretrain.plateau(steps[:5], flat[:5])


def test_a_continued_pretraining_run_extends_the_curve(tmp_path):
    segments = []
    for index, (steps, results) in enumerate([([500, 1000], [[1.0], [2.0]]), ([500, 1000, 1500], [[3.0], [4.0], [5.0]])]):
        folder = tmp_path / str(index)
        folder.mkdir()
        np.savez(folder / "evaluations.npz", timesteps=np.array(steps), results=np.array(results))
        segments.append(folder / "model.zip")
    timesteps, returns = pretrain._curve(segments)
    assert timesteps.tolist() == [500, 1000, 1500, 2000, 2500]  # the continuation's steps count on from 1000
    assert returns[:, 0].tolist() == [1.0, 2.0, 3.0, 4.0, 5.0]


def test_a_pretraining_step_reuses_a_finished_run_and_clears_a_crashed_one(tmp_path):
    folder = tmp_path / "TagFlicker"
    final = folder / "ppo" / "rlhg-TagFlicker-v0_1" / "rlhg-TagFlicker-v0.zip"
    (folder / "leftover").mkdir(parents=True)  # a crashed run: a folder without its final zip
    write_zip = f"import pathlib; p = pathlib.Path({str(final)!r}); p.parent.mkdir(parents=True); p.write_text('trained')"
    assert pretrain._train_once([sys.executable, "-c", write_zip], folder, "TagFlicker", "ppo", "test") == final
    assert final.read_text() == "trained" and not (folder / "leftover").exists()
    assert (folder / "train.log").is_file()
    fail = [sys.executable, "-c", "raise SystemExit(1)"]  # a finished run is not trained again
    assert pretrain._train_once(fail, folder, "TagFlicker", "ppo", "test") == final and final.read_text() == "trained"


def _fake_continuation(out, done, task):
    """A finished continuation of the committed TagFlicker pi_0 from ``done`` steps, as the zoo leaves it."""
    folder = out / f"TagFlicker_from_{done}" / "ppo" / "rlhg-TagFlicker-v0_1"
    folder.mkdir(parents=True)
    (folder / "rlhg-TagFlicker-v0.zip").write_bytes(f"continued from {done}".encode())
    steps = np.arange(1, len(task) + 1) * 1000
    np.savez(folder / "evaluations.npz", timesteps=steps, results=np.stack([task, np.array(task) + 2.0], axis=1))


def test_continuing_the_committed_pi0_appends_to_its_curve_until_it_plateaus(tmp_path, monkeypatch):
    committed = tmp_path / "pretrained"
    committed.mkdir()
    (tmp_path / "docs").mkdir()
    monkeypatch.setattr(tradeoff, "PRETRAINED_DIR", committed)
    monkeypatch.setattr(pretrain, "PRETRAINED_DIR", committed)
    monkeypatch.setattr(pretrain, "ROOT", tmp_path)
    target = tradeoff.pretrained_zip("TagFlicker")
    target.write_bytes(b"pi_0 at 8000 steps")
    curve = {"timesteps": list(range(1000, 9000, 1000)), "task_mean": [1.0, 2, 3, 4, 5, 6, 7, 8]}  # no sems kept
    target.with_suffix(".json").write_text(json.dumps({"game": "TagFlicker", "algo": "ppo", "seed": 0, "curve": curve}))
    out = tmp_path / "runs"

    _fake_continuation(out, 8000, [9.0, 10.0, 11.0, 12.0])  # still rising: refused, the committed zip untouched
    with pytest.raises(RuntimeError, match="has not plateaued"):
        pretrain.continue_committed("TagFlicker", 4000, out, 1000, 2)
    assert target.read_bytes() == b"pi_0 at 8000 steps"

    record = pretrain.continue_committed("TagFlicker", 4000, out, 1000, 2, force=True)
    assert record["curve"]["timesteps"][-5:] == [8000, 9000, 10000, 11000, 12000]
    assert record["curve"]["task_mean"][-4:] == [10.0, 11.0, 12.0, 13.0]  # the mean of the two episodes
    assert record["curve"]["task_sem"][:8] == [None] * 8 and record["curve"]["task_sem"][-1] == pytest.approx(1 / 2**0.5)
    assert record["continuations"] == [{"from_steps": 8000, "steps": 4000, "seed": 2}]
    assert target.read_bytes() == b"continued from 8000"
    assert json.loads(target.with_suffix(".json").read_text()) == record

    _fake_continuation(out, 12000, [14.0] * 12)  # the second continuation, flat: plateaued, with the next seed
    record = pretrain.continue_committed("TagFlicker", 12000, out, 1000, 2)
    assert record["steps"] == 24000 and record["plateau"]["plateaued"]
    assert [c["seed"] for c in record["continuations"]] == [2, 3]
    assert target.read_bytes() == b"continued from 12000"
    assert (tmp_path / "docs" / "pi0_TagFlicker.png").stat().st_size > 0


def _write_behaviour(folder):
    agents = {"pi_0": {"distance_to_human": 0.6, "within_reach_together": 0.2}}
    agents["hre_alpha2"] = {"distance_to_human": 0.5, "within_reach_together": 0.25, "seeds": 5}
    record = {"game": "Tag", "partner": "novice", "steps_per_env": 10, "agents": agents}
    (folder / "behaviour_Tag.json").write_text(json.dumps(record))


def _write_eval(path, task, human):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"task": list(task), "human": list(human)}))


def test_summary_of_known_evaluations(tmp_path):
    alphas = (1.0, 2.0)
    rng = np.random.default_rng(0)
    # Every method's human return rises by 1 per unit of alpha while the task falls by 0.2 (from 10).
    for seed in (0, 1):
        for run in tradeoff.frontier_runs("Tag", seed, alphas):
            alpha = run.params.get("alpha", 0.0)
            bonus = 0.5 if run.name.startswith("rlhg_gain") else 0.0
            task = 10.0 - 0.2 * alpha + rng.normal(0, 0.1, 20)
            _write_eval(run.folder(tmp_path) / "eval_novice.json", task, 4.0 + alpha + bonus + rng.normal(0, 0.1, 20))
    _write_eval(tmp_path / "Tag" / "pi_0" / "eval_novice.json", np.full(20, 9.0), np.full(20, 3.0))
    games = tradeoff.summarize(tmp_path, ["Tag"], [0, 1], alphas, reps=200, behaviour_dir=tmp_path)["games"]
    assert set(games["Tag"]) == {"headline", "novice"}  # no evaluation with the expert here
    summary = games["Tag"]["novice"]
    # 95 % of task 10 is 9.5 = alpha 2.5: beyond the last point, so the best feasible point is alpha 2 (human 6)
    hre = summary["matched_retention"]["hre"]
    assert hre["ratio"] == pytest.approx(6.0 / 4.0, abs=0.05) and hre["ci"][0] < hre["ratio"] < hre["ci"][1]
    assert summary["matched_retention"]["rlhg_gain"]["ratio"] == pytest.approx(6.5 / 4.0, abs=0.05)
    assert summary["points"]["pi_0"]["task"] == 9.0 and summary["points"]["hre_alpha2"]["seeds"] == [0, 1]
    assert set(summary["improvement_over_hre"]) == {
        "rlhg_gain_alpha1",
        "rlhg_gain_alpha2",
        *[f"rlhg_positive_gain_alpha{a:g}" for a in alphas],
    }
    assert summary["improvement_over_hre"]["rlhg_gain_alpha2"]["probability"] == 1.0
    assert (tmp_path / "frontier_Tag_novice.png").stat().st_size > 10_000
    _write_behaviour(tmp_path)
    tradeoff.summarize(tmp_path, ["Tag"], [0, 1], alphas, reps=20, behaviour_dir=tmp_path)
    text = (tmp_path / "results.md").read_text()
    assert "## How the agents play: Tag with novice" in text and "| hre_alpha2 | 5 | 0.500 | 0.250 |" in text
    assert "| rlhg_gain |" in text and "P(improvement)" in text


def test_every_agent_meets_the_held_out_partners_on_their_own_episode_count(tmp_path, monkeypatch):
    from sb3_rlhg.study import jobs

    calls = []
    monkeypatch.setattr(jobs, "train", lambda run, out, scale: None)
    monkeypatch.setattr(jobs, "evaluate", lambda run, out, partner, n, eval_seed: calls.append((run.name, partner, n)))
    monkeypatch.setattr(jobs, "evaluate_zip", lambda *args: calls.append(("pi_0", args[3], args[4])))
    from sb3_rlhg.study.frontier_cli import run_all

    run_all(["Tag"], [0], tmp_path, 1.0, (2.0,), ("hre",))
    expected = {"novice": 200, "expert": 200, "sluggish": 50, "erratic": 50}
    assert set(runs.GAMES["Tag"]["heldout"]) == {"sluggish", "erratic"}
    for name in ("pi_0", "ppo_continued", "hre_alpha2"):
        assert {partner: n for agent, partner, n in calls if agent == name} == expected
    assert runs.eval_partners("Tag", heldout=False) == runs.GAMES["Tag"]["eval"]


def test_results_summary_keeps_the_alpha2_keys_and_adds_frontiers_and_matched_ratios(tmp_path):
    alphas = (1.0, 2.0)
    for seed in (0, 1):
        for run in tradeoff.frontier_runs("Tag", seed, alphas):
            alpha = run.params.get("alpha", 0.0)
            _write_eval(run.folder(tmp_path) / "eval_novice.json", np.full(10, 10.0 - 0.1 * alpha), np.full(10, 4.0 + alpha))
    _write_eval(tmp_path / "Tag" / "pi_0" / "eval_novice.json", np.full(10, 9.0), np.full(10, 3.0))
    frontiers = tradeoff.summarize(tmp_path, ["Tag"], [0, 1], alphas, reps=50, behaviour_dir=tmp_path)
    first_study = {"games": {"Overcooked-coordination_ring": {"hre": {"human_return_iqm": 1.0}}, "Tag": {"old": 1}}}
    games = tradeoff.results_summary(frontiers, first_study)["games"]
    tag = games["Tag"]
    assert tag["study"] == 2 and "old" not in tag and games["Overcooked-coordination_ring"]["study"] == 1
    assert tag["rlhg"]["human_return_iqm"] == 6.0 and tag["ppo_pretrained"]["task_return_iqm"] == 9.0
    assert tag["hre"]["seeds"] == [0, 1] and tag["eval_partners"]["novice"]["hre_alpha1"]["human_per_seed"] == [5.0, 5.0]
    assert set(tag["frontier"]) == {"hre", "rlhg", "rlhg_positive_gain"}
    assert [row["alpha"] for row in tag["frontier"]["rlhg"]] == [0.0, 1.0, 2.0]
    assert set(tag["frontier"]["hre"][2]) == {
        "alpha",
        "task_return_iqm",
        "task_return_ci",
        "human_return_iqm",
        "human_return_ci",
    }
    # task 9.8 at alpha 2 is above 95 % of 10: the best feasible point, human 6 over PPO continued's 4
    assert tag["matched"]["rlhg_positive_gain"]["human_ratio"] == pytest.approx(1.5)
    assert len(tag["matched"]["hre"]["human_ratio_ci"]) == 2
