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
    assert "V_phi explained variance after Stage I" in out and "of the variance of the human's returns" in out
    assert "rlhg vs ppo_continued: human return" in out and "hre vs ppo_continued: human return" in out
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


def test_bench_throughput_breakdown_times_each_part_of_both_algorithms():
    out = run_script(
        "bench_throughput.py", "--breakdown", "--n-steps", "64", "--batch-size", "64", "--rounds", "2", "--n-envs", "2"
    )
    parts = dict(line.split(": ") for line in out.strip().splitlines() if ": " in line)
    names = [f"{algo} {part}" for algo in ("ppo", "rlhg") for part in ("collect_rollouts", "train")]
    assert list(parts) == [*names, "critic step (us)"]
    for name in names:
        assert parts[name].endswith(" s per 256 steps") and float(parts[name].split()[0]) > 0
    assert float(parts["critic step (us)"]) > 0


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


def _episode_returns(rng, task: float, human: float, n: int = 50, task_sd: float = 2.0, human_sd: float = 1.0):
    import numpy as np

    from sb3_rlhg.evaluation import EpisodeReturns

    h = rng.normal(human, human_sd, n)
    return EpisodeReturns(rng.normal(task, task_sd, n), h, h[:, None], np.ones(n, bool), np.full(n, 100))


def test_quickstart_figure_reads_well():
    """Task and human return on panels of their own, each zoomed to its data; CIs on every point; legends cover nothing."""
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np

    from sb3_rlhg.experiment import PipelineResult
    from sb3_rlhg.plotting import agent_comparison_figure

    rng = np.random.default_rng(0)
    agents = {"ppo_continued": (23, 4.4), "rlhg": (22.8, 4.7), "hre": (23.1, 4.6)}
    result = PipelineResult(seed=0, returns={name: _episode_returns(rng, *means) for name, means in agents.items()})
    fig = agent_comparison_figure([result], "test")
    fig.canvas.draw()
    task_axes, human_axes, trade_off = fig.axes
    # zoomed: a human return of ~4.5 is not drawn on an axis that reaches the task's ~23, nor from 0
    assert task_axes.get_ylim()[0] > 15 and human_axes.get_ylim()[1] < 10 and human_axes.get_ylim()[0] > 2
    assert trade_off.get_xlim()[0] > 15 and trade_off.get_ylim()[0] > 2
    for axes in (task_axes, human_axes):
        low, high = axes.get_ylim()
        assert high - low < 4, "the panel's range should be a few CIs, not the whole scale"
    # human panel: the error bar of each agent is the 95 % CI of its 50 episodes (sd 1)
    bars = [c for c in human_axes.containers if isinstance(c, matplotlib.container.ErrorbarContainer)]
    assert len(bars) == 3
    for container in bars:
        (segment,) = container.lines[2][0].get_segments()
        np.testing.assert_allclose(segment[1, 1] - segment[0, 1], 2 * 1.96 / np.sqrt(50), rtol=0.3)
    renderer = fig.canvas.get_renderer()
    for axes in (task_axes, human_axes, trade_off):
        legend = axes.get_legend().get_window_extent(renderer)
        assert not legend.overlaps(axes.get_window_extent(renderer)), "legends sit below the axes"


def test_verdict_says_whether_the_difference_is_distinguishable():
    import numpy as np

    from sb3_rlhg.experiment import PipelineResult, difference, explained_variance_meaning, verdict

    rng = np.random.default_rng(1)
    clear = PipelineResult(
        seed=0, returns={"ppo_continued": _episode_returns(rng, 20, 4.0, n=400), "rlhg": _episode_returns(rng, 20, 6.0, n=400)}
    )
    human = difference([clear], "rlhg", "human")
    assert human.distinguishable and 1.7 < human.mean < 2.3 and human.low < human.mean < human.high
    np.testing.assert_allclose(human.high - human.low, 2 * 1.96 * np.sqrt(2 / 400), rtol=0.2)
    line = verdict([clear], "rlhg")
    assert "rlhg raised the human's return" in line and "no distinguishable task cost" in line and "400 episodes" in line
    # overlapping CIs: said so, with what to run
    close = PipelineResult(
        seed=0, returns={"ppo_continued": _episode_returns(rng, 20, 4.4, n=20), "rlhg": _episode_returns(rng, 20, 4.5, n=20)}
    )
    assert "no human difference distinguishable at this many episodes and seeds" in verdict([close], "rlhg")
    assert "--seeds" in verdict([close], "rlhg")
    # several seeds: a paired t-interval over the seeds' differences
    seeds = [
        PipelineResult(
            seed=s,
            returns={"ppo_continued": _episode_returns(rng, 20, 4, n=30), "rlhg": _episode_returns(rng, 20, 4 + d, n=30)},
        )
        for s, d in enumerate([1.0, 1.2, 0.9, 1.1])
    ]
    several = difference(seeds, "rlhg", "human")
    assert several.over == "4 seeds, paired" and several.distinguishable
    assert "clean signal" in explained_variance_meaning(0.85) and "mostly noise" in explained_variance_meaning(0.1)
    assert "26%" in explained_variance_meaning(0.258)
