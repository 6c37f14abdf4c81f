"""
The study (issue 5): does RLHG help the human? PPO pretraining with a novice scripted human, then
from the same checkpoint (a) PPO continued for the same number of steps, (b) HRE, (c) RLHG; several
seeds; every final agent evaluated with the novice and the expert partner; plus ablations on one game.

Every training run is a zoo CLI run (``python -m sb3_rlhg.train ...``) in its own folder, which can be
rerun alone (the command is saved in the folder's ``DONE.json``). The study is resumable: a run or an
evaluation whose ``DONE.json`` / ``eval_<partner>.json`` exists is skipped; a run folder without it
(killed half-way) is removed and redone. Files are written atomically.

    .venv/bin/python scripts/study.py                          # KAZ and Tag, 5 seeds, ablations on Tag
    .venv/bin/python scripts/study.py --games Tag --seeds 0 1 --scale 0.1
    .venv/bin/python scripts/study.py --summarize-only         # tables and plots from what has run
    .venv/bin/python scripts/study.py --games Overcooked-cramped_room Overcooked-coordination_ring --ablations-on ""

Writes ``<out>/summary.json`` (IQM and 95 % stratified-bootstrap CIs over seeds, with rliable) and
``<out>/results.md`` with the tables and plots; ``--publish`` also copies them to ``results/summary.json``
and ``docs/results.md``.
"""

import argparse
import json
import pathlib
import platform
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))  # study_report

#: Per game: the gymnasium id, the step budgets (pretraining, extra steps for every continuation, Stage I),
#: the partner the agents train with, the partners they are evaluated with, and the headline evaluation partner.
SCRIPTED = {"train": {"partner": "novice"}, "eval": {"novice": {"partner": "novice"}, "expert": {"partner": "expert"}}}
CLONES = "runs/overcooked_clones"  # scripts/clone_overcooked_humans.py writes <layout>/bc.zip and h_proxy.zip here


def _overcooked(layout: str) -> dict:
    clone = {"partner_deterministic": False}  # behaviour-cloned humans sample their actions
    return {
        "env": f"rlhg/Overcooked-{layout}-v0",
        # Smaller budgets than KAZ/Tag: Overcooked steps at ~970/s here (the BC partner is an MLP forward per step),
        # and two layouts x 5 seeds had to fit beside the KAZ/Tag study on 2 cores in one session.
        "pretrain": 250_000,
        "extra": 100_000,
        "stage1": 20_000,
        "layout": layout,
        # Carroll et al.'s protocol: train with BC (cloned from the train trials), evaluate with H_proxy (test trials).
        "train": {"partner": f"{CLONES}/{layout}/bc.zip", **clone, "reward_shaping": 1.0},
        "eval": {"H_proxy": {"partner": f"{CLONES}/{layout}/h_proxy.zip", **clone}},
        # Stochastic agents, as Carroll et al. evaluate: an argmax policy gets stuck in Overcooked (PPO from the BC
        # clone, 62k steps: 3.75 soups with H_proxy deterministic against 5.08 sampled, 12 episodes each).
        "eval_deterministic": False,
        "headline": "H_proxy",
    }


GAMES = {
    "KAZ": {
        "env": "rlhg/KAZ-v0",
        "pretrain": 300_000,
        "extra": 150_000,
        "stage1": 30_000,
        **SCRIPTED,
        # Sampled actions: argmax misleads on KAZ (seed 0's PPO continued: 12.9 task by argmax against 28.0 sampled
        # and 26-32 on its training curve; results/eval_mode_KAZ.json). The argmax files are kept as _argmax.json.
        "eval_deterministic": False,
        "headline": "novice",
    },
    "Tag": {"env": "rlhg/Tag-v0", "pretrain": 300_000, "extra": 150_000, "stage1": 30_000, **SCRIPTED, "headline": "novice"},
    "Overcooked-cramped_room": _overcooked("cramped_room"),
    "Overcooked-coordination_ring": _overcooked("coordination_ring"),
}
AGENTS = ("ppo_pretrained", "ppo_continued", "hre", "rlhg")


def evaluates_by_argmax(game: str) -> bool:
    """Whether the study evaluates ``game``'s agents with argmax actions (else they sample)."""
    return GAMES[game].get("eval_deterministic", True)


@dataclass
class Run:
    """One zoo CLI training run of the study."""

    game: str
    seed: int
    name: str  # ppo_pretrained, ppo_continued, hre, rlhg, or an ablation name
    algo: str
    params: dict[str, object] = field(default_factory=dict)  # -params overrides
    env_kwargs: dict[str, object] = field(default_factory=dict)
    start_from_pretrained: bool = False  # -i (ppo) or pretrained_agent (rlhg / hre)

    def folder(self, out: pathlib.Path) -> pathlib.Path:
        return out / self.game / f"seed{self.seed}" / self.name


def runs_for(game: str, seed: int, ablations: bool, diagnostics: bool = False) -> list[Run]:
    """
    The study's runs for one game and seed; the pretraining run comes first. ``ablations`` adds the
    ablation runs, ``diagnostics`` the runs that test a finding on every seed (the ablation game's).
    """
    # V_phi, V_omega and V_H fit well at lr 1e-3 (Stage I with 10 epochs): measured on CoinShare, where V_phi's
    # explained variance rose from 0.16-0.32 (lr 3e-4, 4 epochs) to 0.83-0.87. HRE gets the same human learning rate.
    human = {"human_learning_rate": 1e-3}
    stage1 = {"primitive_value_epochs": 10}
    novice = dict(GAMES[game]["train"])  # the training partner (the novice, or Overcooked's BC clone)
    gated = {**novice, "filler": "pretrained"}  # agent-only episodes: the frozen pi_0 plays the seat
    runs = [
        Run(game, seed, "ppo_pretrained", "ppo", env_kwargs=novice),
        Run(game, seed, "ppo_continued", "ppo", env_kwargs=novice, start_from_pretrained=True),
        Run(game, seed, "hre", "hre", params={"beta": 0.8, **human}, env_kwargs=gated, start_from_pretrained=True),
        Run(game, seed, "rlhg", "rlhg", {"beta": 0.8, **human, **stage1}, env_kwargs=gated, start_from_pretrained=True),
    ]
    if ablations:
        runs += [
            Run(
                game,
                seed,
                "rlhg_positive_gain",
                "rlhg",
                {"beta": 0.8, "human_advantage": "positive_gain", **human, **stage1},
                gated,
                True,
            ),
            *[
                Run(game, seed, f"rlhg_alpha{a}", "rlhg", {"beta": 0.8, "alpha": float(a), **human, **stage1}, gated, True)
                for a in (0, 1, 4)
            ],
            Run(game, seed, "rlhg_beta1", "rlhg", {"beta": 1.0, **human, **stage1}, novice, True),
        ]
    if diagnostics:
        # V_H warm-started from V_phi after Stage I (a diagnosis of the cold-start human critic, see docs/results.md)
        warm = {"beta": 0.8, "warm_start_human_critic": True, **human, **stage1}
        runs.append(Run(game, seed, "rlhg_warm", "rlhg", warm, gated, True))
    return runs


def find_run(game: str, seed: int, name: str) -> Run:
    """The study's run ``name`` of ``game`` and ``seed`` (with its algorithm, params and env kwargs), for the diagnostics."""
    for run in runs_for(game, seed, ablations=True, diagnostics=True):
        if run.name == name:
            return run
    raise ValueError(f"the study has no run {name!r}; expected one of {[r.name for r in runs_for(game, seed, True, True)]}")


def has_ablations(game: str, seed: int, ablations_on: str | None, ablation_seeds: list[int] | None) -> bool:
    """Whether ``seed`` of ``game`` gets the ablation runs (the ablation game; all seeds unless listed)."""
    return game == ablations_on and (ablation_seeds is None or seed in ablation_seeds)


def _write_json_atomic(path: pathlib.Path, payload: dict) -> None:
    from wrappers.atomic import atomic_open

    with atomic_open(path, "w") as file:
        json.dump(payload, file, indent=2)


def _cli_value(value: object) -> str:
    return f"'{value}'" if isinstance(value, str) else repr(value)


def final_zip(run: Run, out: pathlib.Path) -> pathlib.Path:
    env_id = GAMES[run.game]["env"]
    return run.folder(out) / run.algo / f"{env_id.replace('/', '-')}_1" / f"{env_id.replace('/', '-')}.zip"


def command(run: Run, out: pathlib.Path, scale: float) -> list[str]:
    budgets = GAMES[run.game]
    steps = budgets["pretrain"] if run.name == "ppo_pretrained" else budgets["extra"]
    conf = ROOT / "zoo_configs" / f"{run.algo}.yml"
    cmd = [sys.executable, "-m", "sb3_rlhg.train", "--algo", run.algo, "--env", budgets["env"], "-conf", str(conf)]
    cmd += ["-n", str(max(int(steps * scale), 1)), "-f", str(run.folder(out)), "--seed", str(run.seed), "--num-threads", "1"]
    cmd += ["--eval-freq", "-1", "--progress"] if sys.stdout.isatty() else ["--eval-freq", "-1"]
    params = dict(run.params)
    pretrained = final_zip(Run(run.game, run.seed, "ppo_pretrained", "ppo"), out)
    if run.start_from_pretrained and run.algo == "ppo":
        cmd += ["-i", str(pretrained)]
    elif run.start_from_pretrained:
        params["pretrained_agent"] = str(pretrained)
        if run.algo == "rlhg":
            params["primitive_value_timesteps"] = max(int(budgets["stage1"] * scale), 1)
    if params:
        cmd += ["-params", *[f"{key}:{_cli_value(value)}" for key, value in params.items()]]
    if run.env_kwargs:
        cmd += ["--env-kwargs", *[f"{key}:{_cli_value(value)}" for key, value in run.env_kwargs.items()]]
    return cmd


def train(run: Run, out: pathlib.Path, scale: float) -> None:
    folder = run.folder(out)
    if (folder / "DONE.json").exists():
        return
    if folder.exists():  # killed half-way: start the run again from nothing
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    cmd = command(run, out, scale)
    print(f"[{time.strftime('%H:%M:%S')}] {run.game} seed {run.seed} {run.name}: {' '.join(cmd[1:])}", flush=True)
    start = time.time()
    with open(folder / "train.log", "w") as log:
        result = subprocess.run(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
    if result.returncode != 0 or not final_zip(run, out).exists():
        raise RuntimeError(f"run {folder} failed (exit {result.returncode}); see {folder / 'train.log'}")
    _write_json_atomic(
        folder / "DONE.json", {"command": cmd, "seconds": round(time.time() - start), "zip": str(final_zip(run, out))}
    )


def ensure_clones(game: str) -> None:
    """Overcooked: build the BC and H_proxy clones of the layout if they are not there yet."""
    layout = GAMES[game].get("layout")
    if layout is None or all((ROOT / CLONES / layout / name).exists() for name in ("bc.zip", "h_proxy.zip")):
        return
    cmd = [sys.executable, str(ROOT / "scripts" / "clone_overcooked_humans.py"), "--layout", layout, "--out-dir", CLONES]
    print(f"[{time.strftime('%H:%M:%S')}] {game}: cloning the human trials: {' '.join(cmd[1:])}", flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)


def evaluate(run: Run, out: pathlib.Path, partner: str, episodes: int, deterministic: bool | None = None) -> dict:
    """
    Task and human return of the run's final agent over ``episodes`` human-agent episodes with ``partner``,
    with the game's evaluation mode (argmax unless ``eval_deterministic`` is False) or, if ``deterministic``
    says otherwise, the other one (written beside it as ``eval_<partner>_sampled.json`` / ``_argmax.json``).
    """
    default = evaluates_by_argmax(run.game)
    deterministic = default if deterministic is None else deterministic
    mode = "" if deterministic == default else ("_argmax" if deterministic else "_sampled")
    path = run.folder(out) / f"eval_{partner}{mode}.json"
    if path.exists():
        return json.loads(path.read_text())
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    import wrappers  # noqa: F401  (registers the ids)
    from sb3_rlhg import HRE, RLHG
    from sb3_rlhg.evaluation import evaluate_human_gain
    from sb3_rlhg.zoo import resolve_partners

    algo = {"ppo": PPO, "hre": HRE, "rlhg": RLHG}[run.algo]
    model = algo.load(final_zip(run, out), device="cpu")
    env_id = GAMES[run.game]["env"]
    env_kwargs = resolve_partners(GAMES[run.game]["eval"][partner])
    probe = gym.make(env_id, **env_kwargs)
    gate = model.observation_space.shape[0] == probe.observation_space.shape[0] + 1  # trained with the task gate
    probe.close()
    env = make_vec_env(env_id, n_envs=4, seed=10_000 + run.seed, env_kwargs={**env_kwargs, "task_gate": gate})
    returns = evaluate_human_gain(model, env, episodes, deterministic=deterministic)
    record = {
        "task": returns.task.tolist(),
        "human": returns.human.tolist(),
        "length": returns.length.tolist(),
        "task_mean": float(returns.task.mean()),
        "human_mean": float(returns.human.mean()),
    }
    _write_json_atomic(path, record)
    return record


def iqm_with_ci(per_seed: np.ndarray, reps: int = 2000) -> tuple[float, list[float]]:
    """IQM over seeds and its 95 % stratified-bootstrap CI (Agarwal et al. 2021, via rliable)."""
    from rliable import library as rly
    from rliable import metrics

    scores = {"agent": per_seed.reshape(-1, 1)}  # (seeds, one task)
    # rliable's StratifiedBootstrap draws its resamples from numpy's global RNG (library.py, update_indices) and
    # ignores random_state; seeding that RNG around the call makes a re-summary give the same CIs.
    global_state = np.random.get_state()
    np.random.seed(0)
    try:
        point, interval = rly.get_interval_estimates(scores, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps)
    finally:
        np.random.set_state(global_state)
    return float(point["agent"][0]), [float(interval["agent"][0, 0]), float(interval["agent"][1, 0])]


def summarize(
    out: pathlib.Path, games: list[str], seeds: list[int], ablations_on: str | None, ablation_seeds: list[int] | None = None
) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {"games": {}, "machine": f"{platform.machine()}, Python {platform.python_version()}, 2 cores, CPU"}
    for game in games:
        game_summary: dict = {"seeds": [], "eval_partners": {}}
        extra = game == ablations_on
        names = [run.name for run in runs_for(game, seeds[0], ablations=extra, diagnostics=extra)]
        for partner in GAMES[game]["eval"]:
            per_agent = {}
            for name in names:
                values = []
                for seed in seeds:
                    path = out / game / f"seed{seed}" / name / f"eval_{partner}.json"
                    if path.exists():
                        record = json.loads(path.read_text())
                        values.append((seed, record["task_mean"], record["human_mean"]))
                if not values:
                    continue
                task = np.array([v[1] for v in values])
                human = np.array([v[2] for v in values])
                task_iqm, task_ci = iqm_with_ci(task)
                human_iqm, human_ci = iqm_with_ci(human)
                per_agent[name] = {
                    "seeds": [v[0] for v in values],
                    "task_return_iqm": task_iqm,
                    "task_return_ci": task_ci,
                    "human_return_iqm": human_iqm,
                    "human_return_ci": human_ci,
                    "task_per_seed": task.tolist(),
                    "human_per_seed": human.tolist(),
                }
            game_summary["eval_partners"][partner] = per_agent
        novice = game_summary["eval_partners"].get(GAMES[game]["headline"], {})
        # games.<Game>.<agent>: evaluated with the headline partner (the novice; H_proxy for Overcooked)
        game_summary.update({name: novice[name] for name in AGENTS if name in novice})
        game_summary["headline_partner"] = GAMES[game]["headline"]
        game_summary["seeds"] = sorted({s for agent in novice.values() for s in agent["seeds"]})
        commands, planned = [], 0
        for seed in seeds:
            ablations = has_ablations(game, seed, ablations_on, ablation_seeds)
            seed_runs = runs_for(game, seed, ablations=ablations, diagnostics=game == ablations_on)
            planned += len(seed_runs)
            for run in seed_runs:
                done = run.folder(out) / "DONE.json"
                if done.exists():
                    commands.append(" ".join(json.loads(done.read_text())["command"][1:]))
        game_summary["commands"] = commands
        game_summary["runs_finished"], game_summary["runs_planned"] = len(commands), planned
        summary["games"][game] = game_summary
    _write_json_atomic(out / "summary.json", summary)
    write_report(out, summary)
    return summary


def write_report(out: pathlib.Path, summary: dict) -> None:
    """
    ``results.md``: per game the tables, the trade-off plot with CIs, seed-by-seed ratios with the targets,
    learning curves and ablation bars; the KAZ throughput table; then the hand-written discussion
    (``docs/results_discussion.md``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import study_report

    lines = ["# Study results (generated by scripts/study.py)", "", f"Machine: {summary['machine']}.", ""]
    games_by_mode: dict[str, list[str]] = {}
    for game in summary["games"]:
        games_by_mode.setdefault("argmax" if evaluates_by_argmax(game) else "sampled", []).append(game)
    acting = "; ".join(f"{mode} on {', '.join(games)}" for mode, games in sorted(games_by_mode.items()))
    lines += [
        "IQM = interquartile mean over seeds, with 95 % stratified-bootstrap confidence intervals (rliable); "
        f"every seed's agent is evaluated over human-agent episodes with the named partner, acting by {acting}.",
        "",
        "**The hand-written discussion at the end of this page says what worked, what did not, and why.**",
        "",
    ]
    for game, game_summary in summary["games"].items():
        budgets = GAMES[game]
        finished, planned = game_summary["runs_finished"], game_summary["runs_planned"]
        lines += [f"# {game}", ""]
        lines += [
            f"Budgets: PPO pretraining {budgets['pretrain']:,} steps; every continuation {budgets['extra']:,} more "
            f"steps from that checkpoint; RLHG's Stage I {budgets['stage1']:,} steps (not counted in the continuation).",
            "",
        ]
        if finished < planned:
            lines += [f"**{game}: partial — {finished} of {planned} planned runs finished; the study resumes.**", ""]
        for partner, agents in game_summary["eval_partners"].items():
            if not agents:
                continue
            lines += [f"## {game}, evaluated with the {partner} partner", ""]
            lines += ["| agent | seeds | task return IQM [95 % CI] | human return IQM [95 % CI] |", "|---|---|---|---|"]
            for name, s in agents.items():
                lines.append(
                    f"| {name} | {len(s['seeds'])} | {s['task_return_iqm']:.2f} [{s['task_return_ci'][0]:.2f}, "
                    f"{s['task_return_ci'][1]:.2f}] | {s['human_return_iqm']:.2f} [{s['human_return_ci'][0]:.2f}, "
                    f"{s['human_return_ci'][1]:.2f}] |"
                )
            lines += [""]
            lines += study_report.ratio_lines(agents, list(agents), targets=partner == budgets["headline"])
            if budgets.get("layout") and partner == budgets["headline"]:
                lines += study_report.carroll_lines(budgets["layout"], {n: agents[n] for n in AGENTS if n in agents})
            figure = f"{game}_{partner}_tradeoff.png"
            fig, ax = plt.subplots(figsize=(6, 4.5))
            for name, s in agents.items():
                x, y = s["task_return_iqm"], s["human_return_iqm"]
                xerr = [[x - s["task_return_ci"][0]], [s["task_return_ci"][1] - x]]
                yerr = [[y - s["human_return_ci"][0]], [s["human_return_ci"][1] - y]]
                ax.errorbar(x, y, xerr=xerr, yerr=yerr, fmt="o", capsize=3, label=name)
            ax.set_xlabel("task return (IQM, 95 % CI)")
            ax.set_ylabel("human return (IQM, 95 % CI)")
            ax.set_title(f"{game}: {partner} partner")
            ax.legend(fontsize=8)
            fig.tight_layout()
            fig.savefig(out / figure, dpi=110)
            plt.close(fig)
            lines += [f"![{game} {partner}]({figure})", ""]
            ablation_names = [n for n in agents if n.startswith("rlhg_")]
            if ablation_names:
                bars = study_report.plot_ablation_bars(
                    out, game, partner, agents, ["ppo_pretrained", "hre", "rlhg", *ablation_names]
                )
                if bars:
                    lines += [f"![{game} {partner} ablations]({bars})", ""]
        seeds = game_summary["seeds"]
        rlhg_names = sorted({n for a in game_summary["eval_partners"].values() for n in a if n.startswith("rlhg")})
        names = [*AGENTS, *(["rlhg_warm"] if "rlhg_warm" in rlhg_names else [])]
        lines += study_report.episode_lines(out, game, budgets["headline"], seeds, names)
        lines += study_report.diagnostic_lines(out, game, seeds, rlhg_names)
        curves = study_report.plot_learning_curves(out, game, seeds, names, budgets["pretrain"])
        if curves:
            lines += [f"## {game}: learning curves", "", f"![{game} learning curves]({curves})", ""]
    lines += study_report.throughput_lines(ROOT / "results" / "throughput_KAZ.json")
    discussion = ROOT / "docs" / "results_discussion.md"
    if discussion.exists():
        lines += [discussion.read_text()]
    (out / "results.md").write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--games", nargs="+", choices=sorted(GAMES), default=["Tag", "KAZ"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--ablations-on", default="Tag", help="the game that gets the ablation runs ('' for none)")
    parser.add_argument(
        "--ablation-seeds", type=int, nargs="+", default=None, help="the seeds that get ablation runs (default: all --seeds)"
    )
    parser.add_argument("--eval-episodes", type=int, default=50)
    parser.add_argument("--scale", type=float, default=1.0, help="multiply every step budget (smoke runs)")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "runs" / "study")
    parser.add_argument("--summarize-only", action="store_true")
    parser.add_argument("--publish", action="store_true", help="copy the summary to results/ and docs/")
    args = parser.parse_args()

    if not args.summarize_only:
        for game in args.games:
            ensure_clones(game)
            for seed in args.seeds:
                ablations = has_ablations(game, seed, args.ablations_on, args.ablation_seeds)
                for run in runs_for(game, seed, ablations=ablations, diagnostics=game == args.ablations_on):
                    train(run, args.out, args.scale)
                    for partner in GAMES[game]["eval"]:
                        evaluate(run, args.out, partner, args.eval_episodes)
    summarize(args.out, args.games, args.seeds, args.ablations_on or None, args.ablation_seeds)
    print(f"wrote {args.out / 'summary.json'} and {args.out / 'results.md'}")
    if args.publish:
        (ROOT / "results").mkdir(exist_ok=True)
        (ROOT / "docs").mkdir(exist_ok=True)
        shutil.copy(args.out / "summary.json", ROOT / "results" / "summary.json")
        shutil.copy(args.out / "results.md", ROOT / "docs" / "results.md")
        for png in args.out.glob("*.png"):
            shutil.copy(png, ROOT / "docs" / png.name)


if __name__ == "__main__":
    main()
