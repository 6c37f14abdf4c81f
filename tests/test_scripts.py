"""The scripts run end to end (tiny budgets) and produce what they promise."""

import json
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run_script(name: str, *args: str, timeout: int = 300) -> str:
    result = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / name), *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout


@pytest.mark.parametrize("game", ["CoinShare", "Tag"])
def test_quickstart_end_to_end(tmp_path, game):
    out = run_script(
        "quickstart.py",
        "--game",
        game,
        "--scale",
        "0.005",
        "--eval-episodes",
        "2",
        "--no-progress-bar",
        "--out",
        str(tmp_path),
    )
    assert "ppo_pretrained" in out and "rlhg" in out and "hre" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["agents"]) == {"ppo_pretrained", "rlhg", "hre"}
    png = (tmp_path / "quickstart.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000
    assert sorted(p.name for p in (tmp_path / "models").iterdir()) == [
        "hre_seed0.zip",
        "ppo_pretrained_seed0.zip",
        "rlhg_seed0.zip",
    ]


def test_bench_throughput_prints_the_ratio_last():
    out = run_script("bench_throughput.py", "--n-steps", "64", "--batch-size", "64", "--rounds", "3", "--n-envs", "2")
    last = out.strip().splitlines()[-1]
    assert last.startswith("rlhg/ppo steps-per-second ratio: ")
    assert 0.1 < float(last.rsplit(" ", 1)[1]) < 10
