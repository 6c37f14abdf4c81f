"""Plots of zoo runs name each run's partner (fake run folders, no training)."""

import collections
import pathlib

import numpy as np
import yaml

TAG = "rlhg-Tag-v0"  # rl-zoo3's folder name for rlhg/Tag-v0


def fake_run(folder: pathlib.Path, algo: str, n: int, config: object = None, args: object = None, human: float = 1.0):
    """A run folder as rl-zoo3 leaves it (``<folder>/<algo>/<env>_<n>/``), no training: evaluations.npz and the saved
    config.yml / args.yml (a dict as the manager dumps it, or rl-zoo3's own OrderedDict dump)."""
    run = folder / algo / f"{TAG}_{n}"
    (run / TAG).mkdir(parents=True)
    steps = np.array([1000, 2000])
    np.savez(run / "evaluations.npz", timesteps=steps, results=np.full((2, 3), 10.0), human_results=np.full((2, 3), human))
    for name, saved in (("config.yml", config), ("args.yml", args)):
        if saved is not None:
            (run / TAG / name).write_text(yaml.dump(saved))  # yaml.dump, as rl-zoo3's _save_config
    return run


def plot(tmp_path: pathlib.Path, *runs: object, labels: tuple[str, ...] = ()) -> tuple[list[str], str]:
    """plot_runs.py on ``runs``: the legend's labels and the title."""
    from sb3_rlhg.zoo import plots

    argv = [*map(str, runs), "-o", str(tmp_path / "curves.png"), *(("--labels", *labels) if labels else ())]
    fig = plots.main(argv)
    title = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return [text.get_text() for text in fig.axes[0].get_legend().get_texts()], title


def test_plot_runs_names_each_runs_partner_and_warns_when_they_differ(tmp_path: pathlib.Path, capsys) -> None:
    logs = tmp_path / "logs"
    expert = {"env_kwargs": {"partner": "expert"}, "n_envs": 4}
    for n in (1, 2):
        fake_run(logs, "ppo", n, expert)
    fake_run(logs, "rlhg", 1, {"env_kwargs": {"partner": "expert", "filler": "expert", "beta": 0.8}})
    fake_run(logs / "pretrain", "ppo", 1, {"env_kwargs": {"partner": "random"}}, human=0.0)

    # the comparison: one partner, named, no warning
    labels, title = plot(tmp_path, logs / "ppo" / f"{TAG}_*", logs / "rlhg" / f"{TAG}_*")
    assert labels == [f"ppo {TAG} (partner: expert) (2 runs)", f"rlhg {TAG} (partner: expert) (1 run)"]
    assert title == "" and "Warning" not in capsys.readouterr().out

    # pi_0 (random) beside RLHG (expert): the labels say so, the title warns
    labels, title = plot(tmp_path, logs / "pretrain" / "ppo" / f"{TAG}_*", logs / "rlhg" / f"{TAG}_*")
    assert labels == [f"ppo {TAG} (partner: random) (1 run)", f"rlhg {TAG} (partner: expert) (1 run)"]
    assert "Warning: Different partners (expert, random)" in title
    assert "Warning: Different partners (expert, random)" in capsys.readouterr().out

    # one glob over both partners: two curves, never averaged; --labels keep the partner
    mixed = tmp_path / "mixed"
    fake_run(mixed, "ppo", 1, expert)
    fake_run(mixed, "ppo", 2, {"env_kwargs": {"partner": "random"}})
    labels, title = plot(tmp_path, mixed / "ppo" / f"{TAG}_*", labels=("PPO",))
    assert labels == ["PPO (partner: expert) (1 run)", "PPO (partner: random) (1 run)"] and "Warning" in title

    # stock rl-zoo3's dumps (OrderedDict, a Python tag), --env-kwargs only in args.yml, the env's default, no config
    other = tmp_path / "other"
    fake_run(other, "ppo", 1, collections.OrderedDict(env_kwargs={"partner": "novice"}, n_envs=1))
    fake_run(other, "ppo", 2, {"n_envs": 1}, collections.OrderedDict(env_kwargs={"partner": "novice"}, seed=2))
    fake_run(other, "a2c", 1, {"n_envs": 1})
    fake_run(other, "dqn", 1)
    zipped = {"env_kwargs": {"partner": "wrappers/overcooked/models/cramped_room/bc.zip"}}
    fake_run(other, "trpo", 1, zipped)
    labels, title = plot(tmp_path, *(other / algo / f"{TAG}_*" for algo in ("ppo", "a2c", "dqn", "trpo")))
    assert labels == [
        f"ppo {TAG} (partner: novice) (2 runs)",
        f"a2c {TAG} (partner: expert) (1 run)",  # no partner key: the env's default
        f"dqn {TAG} (partner: unknown) (1 run)",
        f"trpo {TAG} (partner: cramped_room/bc.zip) (1 run)",
    ]
    assert "Different partners (cramped_room/bc.zip, expert, novice)" in title
