"""The study runs zoo CLI runs, evaluates them, summarises with rliable, and resumes."""

import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run_study(out: pathlib.Path) -> str:
    cmd = [sys.executable, str(ROOT / "scripts" / "study.py"), "--games", "Tag", "--seeds", "0", "--scale", "0.005"]
    cmd += ["--eval-episodes", "2", "--ablations-on", "", "--out", str(out)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    return result.stdout


def test_study_runs_summarises_and_resumes(tmp_path):
    first = run_study(tmp_path)
    for name in ("ppo_pretrained", "ppo_continued", "hre", "rlhg"):
        folder = tmp_path / "Tag" / "seed0" / name
        assert f"seed 0 {name}:" in first
        done = json.loads((folder / "DONE.json").read_text())
        assert done["command"][1:3] == ["-m", "sb3_rlhg.train"]
        for partner in ("novice", "expert"):
            assert len(json.loads((folder / f"eval_{partner}.json").read_text())["human"]) == 2
    summary = json.loads((tmp_path / "summary.json").read_text())
    tag = summary["games"]["Tag"]
    assert set(tag["eval_partners"]["novice"]) == {"ppo_pretrained", "ppo_continued", "hre", "rlhg"}
    for key in ("task_return_iqm", "task_return_ci", "human_return_iqm", "human_return_ci"):
        assert key in tag["rlhg"]
    assert (tmp_path / "results.md").read_text().count("| rlhg |") == 2

    # A run killed half-way (folder without DONE.json) is redone; finished runs are skipped.
    (tmp_path / "Tag" / "seed0" / "rlhg" / "DONE.json").unlink()
    (tmp_path / "Tag" / "seed0" / "rlhg" / "eval_novice.json").unlink()
    second = run_study(tmp_path)
    assert "seed 0 rlhg:" in second and "seed 0 hre:" not in second and "seed 0 ppo_pretrained:" not in second
    assert (tmp_path / "Tag" / "seed0" / "rlhg" / "DONE.json").exists()
