"""The study runs zoo CLI runs, evaluates them, summarises with rliable, and resumes."""

import json
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def run_study(out: pathlib.Path) -> str:
    cmd = [sys.executable, str(ROOT / "scripts" / "study.py"), "--games", "Tag", "--seeds", "0", "--scale", "0.005"]
    cmd += ["--eval-episodes", "2", "--ablations-on", "", "--out", str(out)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    return result.stdout


@pytest.mark.trains
def test_study_runs_summarises_and_resumes(tmp_path):
    first = run_study(tmp_path)
    for name in ("ppo_pretrained", "ppo_continued", "hre", "rlhg"):
        folder = tmp_path / "Tag" / "seed0" / name
        assert f"seed 0 {name}:" in first
        done = json.loads((folder / "run.json").read_text())
        assert done["command"][1:3] == ["-m", "sb3_rlhg.train"] and (folder / done["model"]).is_file()
        assert (folder / done["config"]).name == "config.yml"  # rl-zoo3's resolved config, recorded
        for partner in ("novice", "expert"):
            assert len(json.loads((folder / f"eval_{partner}.json").read_text())["human"]) == 2
    summary = json.loads((tmp_path / "summary.json").read_text())
    tag = summary["games"]["Tag"]
    assert set(tag["eval_partners"]["novice"]) == {"ppo_pretrained", "ppo_continued", "hre", "rlhg"}
    for key in ("task_return_iqm", "task_return_ci", "human_return_iqm", "human_return_ci"):
        assert key in tag["rlhg"]
    report = (tmp_path / "results.md").read_text()
    assert report.count("| rlhg | 1 |") == 4  # the IQM table and the ratio table, for each of the two partners
    assert report.count("The study's targets") == 1  # checked on the headline (novice) partner only
    assert "[the discussion](../discussion/study1.md)" in report and "## What worked" not in report
    for figure in ("Tag_novice_tradeoff.png", "Tag_expert_tradeoff.png", "Tag_learning_curves.png"):
        assert f"](images/{figure})" in report and (tmp_path / "images" / figure).stat().st_size > 10_000

    # A run killed half-way (folder without run.json) is redone; finished runs are skipped.
    (tmp_path / "Tag" / "seed0" / "rlhg" / "run.json").unlink()
    (tmp_path / "Tag" / "seed0" / "rlhg" / "eval_novice.json").unlink()
    second = run_study(tmp_path)
    assert "seed 0 rlhg:" in second and "seed 0 hre:" not in second and "seed 0 ppo_pretrained:" not in second
    assert (tmp_path / "Tag" / "seed0" / "rlhg" / "run.json").exists()
    assert "acting by argmax on Tag." in (tmp_path / "results.md").read_text()

    # The evaluation-mode diagnostic evaluates in the mode the study does not use and keeps the study's file.
    study_eval = (tmp_path / "Tag" / "seed0" / "rlhg" / "eval_novice.json").read_text()
    cmd = [sys.executable, str(ROOT / "scripts" / "diagnose_eval_mode.py"), "--game", "Tag", "--seeds", "0"]
    cmd += ["--episodes", "2", "--out", str(tmp_path), "--json", str(tmp_path / "eval_mode.json")]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    diagnosis = json.loads((tmp_path / "eval_mode.json").read_text())
    assert diagnosis["study_mode"] == "argmax" and set(diagnosis["agents"]) == {
        "ppo_pretrained",
        "ppo_continued",
        "hre",
        "rlhg",
    }
    sampled = json.loads((tmp_path / "Tag" / "seed0" / "rlhg" / "eval_novice_sampled.json").read_text())
    assert diagnosis["agents"]["rlhg"]["sampled_human"] == sampled["human_mean"]
    assert diagnosis["agents"]["rlhg"]["argmax_human"] == json.loads(study_eval)["human_mean"]
    assert (tmp_path / "Tag" / "seed0" / "rlhg" / "eval_novice.json").read_text() == study_eval

    # The agent-only diagnostic plays the RLHG agent with the study's filler in the human's seat.
    cmd = [sys.executable, str(ROOT / "scripts" / "diagnose_agent_only.py"), "--game", "Tag", "--seeds", "0"]
    cmd += ["--episodes", "2", "--out", str(tmp_path), "--json", str(tmp_path / "agent_only.json")]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    (row,) = json.loads((tmp_path / "agent_only.json").read_text())["seeds"]
    assert row["seed"] == 0 and row["agent_only_length"] == row["human_agent_length"] == 100  # Tag's time limit


def _agent(seeds, task, human):
    return {
        "seeds": seeds,
        "task_per_seed": task,
        "human_per_seed": human,
        "task_return_iqm": sum(task) / len(task),
        "human_return_iqm": sum(human) / len(human),
        "task_return_ci": [min(task), max(task)],
        "human_return_ci": [min(human), max(human)],
    }


def test_ratio_table_pairs_seeds_and_checks_the_targets():
    from sb3_rlhg.study.first import report as study_report

    agents = {
        "ppo_pretrained": _agent([0, 1], [10.0, 20.0], [2.0, 4.0]),
        "hre": _agent([0, 1], [10.0, 20.0], [2.0, 4.0]),
        "rlhg": _agent([1, 0], [19.0, 9.6], [6.0, 3.0]),  # seeds in another order: paired by seed, not position
    }
    lines = study_report.ratio_lines(agents, list(agents))
    row = next(line for line in lines if line.startswith("| rlhg |"))
    assert "| 1.50 (1.50..1.50) |" in row and "0.955 (0.950..0.960)" in row
    assert "The study's targets, on the IQMs above:" in lines
    assert "- met: RLHG human return >= 1.3x pretrained (IQM)" in lines
    assert "- **not met**: RLHG task return >= HRE's (IQM)" in lines
    assert not any("targets" in line for line in study_report.ratio_lines(agents, list(agents), targets=False))


def test_progress_drops_the_stage_one_rows(tmp_path):
    from sb3_rlhg.study.first import report as study_report

    run = tmp_path / "rlhg" / "env_1"
    run.mkdir(parents=True)
    steps = [2048, 4096, 2048, 4096, 6144]  # Stage I (2 rollouts), then Stage II restarts the count
    lines = ["time/total_timesteps,rollout/ep_rew_mean"] + [f"{s},{i}" for i, s in enumerate(steps)]
    (run / "progress.csv").write_text("\n".join(lines) + "\n")
    frame = study_report.progress(tmp_path)
    assert frame["time/total_timesteps"].tolist() == [2048, 4096, 6144]
    assert frame["rollout/ep_rew_mean"].tolist() == [2, 3, 4]


def test_headroom_teammates_play_the_ai_seat():
    from sb3_rlhg.study.diagnostics import headroom as diagnose_headroom

    idle = diagnose_headroom.play("Tag", "idle", "novice", episodes=8, seed=0)
    # An idle predator tags only when the fleeing prey runs into it: nearly every team tag is the human's.
    assert idle["human_mean"] <= idle["task_mean"] <= idle["human_mean"] + 1 and idle["episodes"] == 8
    expert = diagnose_headroom.play("Tag", "expert", "novice", episodes=8, seed=0)
    # A scripted expert predator in the AI seat does tag: the team's tags exceed the human's.
    assert expert["task_mean"] > expert["human_mean"] + 5
    assert diagnose_headroom.play("Tag", "expert", "novice", episodes=8, seed=0) == expert  # seeded


def test_headroom_on_kaz_reads_the_archer_rows():
    from sb3_rlhg.study.diagnostics import headroom as diagnose_headroom

    idle = diagnose_headroom.play("KAZ", "idle", "novice", episodes=2, seed=0)
    assert idle["task_mean"] == idle["human_mean"]  # an archer that never shoots kills nothing
    expert = diagnose_headroom.play("KAZ", "expert", "novice", episodes=2, seed=0)  # reshapes the flat obs to rows
    assert expert["task_mean"] > expert["human_mean"]


def test_headroom_on_overcooked_leaves_the_kitchen_to_the_human():
    from sb3_rlhg.study.diagnostics import headroom as diagnose_headroom

    idle = diagnose_headroom.play("Overcooked-cramped_room", "idle", "H_proxy", episodes=4, seed=0)
    # the team's soups are the human's alone, and the human's return adds its potted onions: 3 a soup at least
    assert idle["task_mean"] > 0 and idle["human_mean"] >= 4 * idle["task_mean"]
    with pytest.raises(ValueError, match="no scripted 'expert' player"):
        diagnose_headroom.play("Overcooked-cramped_room", "expert", "H_proxy", episodes=1, seed=0)


def test_episode_table_pools_seeds_and_relates_length_to_the_human(tmp_path):
    from sb3_rlhg.study.first import report as study_report

    for seed, lengths in ((0, [100, 300]), (1, [200, 400])):
        folder = tmp_path / "KAZ" / f"seed{seed}" / "rlhg"
        folder.mkdir(parents=True)
        record = {"length": lengths, "human": [n * 0.03 for n in lengths], "task": [n * 0.06 for n in lengths]}
        (folder / "eval_novice.json").write_text(json.dumps(record))
    fixed = tmp_path / "KAZ" / "seed0" / "hre"
    fixed.mkdir(parents=True)
    (fixed / "eval_novice.json").write_text(json.dumps({"length": [400, 400], "human": [1, 3], "task": [2, 4]}))
    lines = study_report.episode_lines(tmp_path, "KAZ", "novice", [0, 1], ["rlhg", "hre", "ppo_continued"])
    assert "| rlhg | 4 | 250 | 3.00 | 1.00 | 0.50 |" in lines
    assert "| hre | 2 | 400 | 0.50 | — | 0.67 |" in lines  # fixed-length episodes: no correlation
    assert not any(line.startswith("| ppo_continued") for line in lines)  # no evaluation files, no row


def test_iqm_ci_is_reproducible_and_leaves_the_global_rng_alone():
    import numpy as np

    from sb3_rlhg.study.stats import iqm_with_ci

    per_seed = np.array([18.96, 20.02, 20.24, 25.1, 20.72])
    np.random.seed(5)
    expected_next = np.random.rand()
    np.random.seed(5)
    first, second = iqm_with_ci(per_seed, reps=500), iqm_with_ci(per_seed, reps=500)
    assert first == second  # the same runs summarised twice give the same CI
    assert np.random.rand() == expected_next
    iqm, (low, high) = first
    assert low <= iqm <= high and iqm == np.mean(np.sort(per_seed)[1:4])  # 5 seeds: IQM = mean of the middle 3
