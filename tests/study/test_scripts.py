"""The scripts run end to end (tiny budgets) and produce what they promise."""

import json
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def run_script(name: str, *args: str, timeout: int = 300) -> str:
    result = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / name), *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout


@pytest.mark.trains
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
    assert "ppo_pretrained" in out and "ppo_continued" in out and "rlhg" in out and "hre" in out
    # Tag starts from its committed, converged pi_0; CoinShare has none and pretrains
    assert ("pi_0 from" in out and "rlhg-Tag-v0.zip" in out) if game == "Tag" else "PPO pretraining" in out
    # the table says what its numbers are, with a 95 % CI over the episodes of the one seed
    assert "Return per episode (mean, 95 % CI over the 2 episodes; 2 evaluation episodes per agent and seed)" in out
    assert "± 0.00" not in out
    assert "V_phi explained variance after Stage I" in out and "1 means V_phi predicts" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["agents"]) == {"ppo_pretrained", "ppo_continued", "rlhg", "hre"}
    png = (tmp_path / "quickstart.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000
    assert sorted(p.name for p in (tmp_path / "models").iterdir()) == [
        "hre_seed0.zip",
        "ppo_continued_seed0.zip",
        "ppo_pretrained_seed0.zip",
        "rlhg_seed0.zip",
    ]


def test_bench_throughput_prints_the_ratio_last():
    out = run_script("bench_throughput.py", "--n-steps", "64", "--batch-size", "64", "--rounds", "3", "--n-envs", "2")
    last = out.strip().splitlines()[-1]
    assert last.startswith("rlhg/ppo steps-per-second ratio: ")
    assert 0.1 < float(last.rsplit(" ", 1)[1]) < 10


def test_bench_throughput_compares_the_recurrent_pair_with_recurrent():
    args = (
        "--recurrent",
        "--lstm-hidden-size",
        "8",
        "--n-steps",
        "32",
        "--batch-size",
        "32",
        "--rounds",
        "2",
        "--n-envs",
        "2",
    )
    lines = run_script("bench_throughput.py", *args).strip().splitlines()
    assert lines[-2] == "rlhg = RecurrentRLHG, ppo = RecurrentPPO"
    assert 0.1 < float(lines[-1].rsplit(" ", 1)[1]) < 10


def test_quickstart_figure_reads_well():
    """Axes from 0, error bars on every bar, and legends that cover no bar."""
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np

    from sb3_rlhg.evaluation import EpisodeReturns
    from sb3_rlhg.experiment import PipelineResult
    from sb3_rlhg.plotting import agent_comparison_figure

    rng = np.random.default_rng(0)

    def returns(task: float, human: float) -> EpisodeReturns:
        h = rng.normal(human, 1.0, 50)
        return EpisodeReturns(rng.normal(task, 2.0, 50), h, h[:, None], np.ones(50, bool), np.full(50, 100))

    result = PipelineResult(seed=0, returns={"ppo_pretrained": returns(20, 4), "rlhg": returns(19, 6), "hre": returns(21, 5)})
    fig = agent_comparison_figure([result], "test")
    fig.canvas.draw()
    bars_axes, trade_off = fig.axes
    assert bars_axes.get_ylim()[0] == 0 and trade_off.get_xlim()[0] == 0 and trade_off.get_ylim()[0] == 0
    containers = bars_axes.containers
    bar_containers = [c for c in containers if isinstance(c, matplotlib.container.BarContainer)]
    assert len(bar_containers) == 2 and all(c.errorbar is not None for c in bar_containers)
    caps = bar_containers[1].errorbar.lines[2][0].get_segments()  # human: the CI of 50 episodes, sd 1
    np.testing.assert_allclose([seg[1, 1] - seg[0, 1] for seg in caps], 2 * 1.96 / np.sqrt(50), rtol=0.25)
    renderer = fig.canvas.get_renderer()
    for axes in (bars_axes, trade_off):
        legend = axes.get_legend().get_window_extent(renderer)
        for patch in bars_axes.patches:
            assert not legend.overlaps(patch.get_window_extent(renderer))
