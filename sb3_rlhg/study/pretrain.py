"""
The converged pi_0 of the frontiers and the memory study: PPO with the training partner, trained with periodic
evaluations (a zoo CLI run), checked against a plateau criterion, and committed as ``zoo_configs/pretrained/<env>.zip``
with its curve.

Plateau criterion (:func:`plateau`): the mean evaluated task return over the last quarter of the run's evaluations
is less than ``tolerance`` (default 3 %) above the mean over the quarter before it. A run that fails it is not
copied unless asked (``force``): train longer instead, from scratch (``--steps``) or by continuing the finished run
(``--extend``: the zoo's ``-i``; the study's learning rates are constant, so this is the same as training on).
When that run's folder is gone, ``--continue-committed`` continues the committed zip itself, as often as needed: its
JSON record holds the curve so far, and each continuation appends to it.
"""

import json
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np

from sb3_rlhg.files import atomic_open, write_json_atomic
from sb3_rlhg.study.publish import IMAGES, RESULTS_PAGES
from sb3_rlhg.study.runs import GAMES, PRETRAINED_DIR, ROOT, STUDY_CONFIGS, TRAIN_TORCH_THREADS, pretrained_zip, zoo_zip


def plateau(timesteps: np.ndarray, returns: np.ndarray, tolerance: float = 0.03) -> dict:
    """Whether an evaluation curve has plateaued: the last quarter's mean within ``tolerance`` of the quarter before."""
    quarter = len(returns) // 4
    if quarter < 2:
        raise ValueError(f"the plateau check needs at least 8 evaluations, got {len(returns)}")
    last, before = float(np.mean(returns[-quarter:])), float(np.mean(returns[-2 * quarter : -quarter]))
    gain = (last - before) / abs(before) if before else float("inf")
    return {
        "last_quarter_mean": last,
        "previous_quarter_mean": before,
        "relative_gain": gain,
        "tolerance": tolerance,
        "plateaued": bool(gain < tolerance),
        "window_steps": [int(timesteps[-2 * quarter]), int(timesteps[-quarter]), int(timesteps[-1])],
    }


def plot_curve(timesteps: np.ndarray, mean: np.ndarray, sem: np.ndarray, check: dict, path: pathlib.Path, title: str) -> None:
    """The evaluated task return (mean and standard error over the evaluation episodes) against steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axis = plt.subplots(figsize=(7, 4))
    axis.plot(timesteps, mean, label="evaluated task return")
    axis.fill_between(timesteps, mean - sem, mean + sem, alpha=0.25)
    start, middle, end = check["window_steps"]
    axis.hlines(check["previous_quarter_mean"], start, middle, colors="grey", linestyles="--")
    axis.hlines(check["last_quarter_mean"], middle, end, colors="black", linestyles="--", label="quarter means")
    axis.set_xlabel("environment steps")
    axis.set_ylabel("task return")
    verdict = "plateaued" if check["plateaued"] else "still rising"
    axis.set_title(f"{title}: {verdict} (last quarter {check['relative_gain']:+.1%} on the one before)", fontsize=10)
    axis.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _zoo_cmd(
    env_id: str, steps: int, folder: pathlib.Path, seed: int, eval_freq: int, eval_episodes: int, algo: str = "ppo"
) -> list:
    conf = str(STUDY_CONFIGS / f"{algo}.yml")
    cmd = [sys.executable, "-m", "sb3_rlhg.train", "--algo", algo, "--env", env_id, "-conf", conf]
    cmd += ["-n", str(steps), "-f", str(folder), "--seed", str(seed), "--num-threads", str(TRAIN_TORCH_THREADS)]
    return cmd + ["--eval-freq", str(eval_freq), "--eval-episodes", str(eval_episodes), "--n-eval-envs", "4"]


def _label(game: str, algo: str) -> str:
    """The pi_0's name in run folders and plots: the game, with ``-lstm`` for the recurrent one."""
    return game if algo == "ppo" else f"{game}-lstm"


def _train_once(cmd: list, folder: pathlib.Path, game: str, algo: str, what: str) -> pathlib.Path:
    """Run the zoo ``cmd`` into ``folder`` unless its final zip is there (a crashed run's folder is cleared first);
    return that zip."""
    final = zoo_zip(folder, algo, GAMES[game]["env"])
    if final.exists():
        return final
    if folder.exists():
        shutil.rmtree(folder)
    print(f"[{time.strftime('%H:%M:%S')}] {what}: {' '.join(cmd[1:])}", flush=True)
    folder.mkdir(parents=True)
    with open(folder / "train.log", "w") as log:
        subprocess.run(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, check=True)
    return final


def _mean_sem(returns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per evaluation (rows of ``returns``): the mean task return and its standard error over the episodes."""
    return returns.mean(axis=1), returns.std(axis=1) / np.sqrt(returns.shape[1])


def pretrain(
    game: str,
    steps: int,
    out: pathlib.Path,
    eval_freq: int,
    eval_episodes: int,
    seed: int = 0,
    force: bool = False,
    extend: int = 0,
    algo: str = "ppo",
) -> dict:
    """Train ``game``'s pi_0 (or reuse a finished run in ``out``), optionally continue it for ``extend`` more steps,
    check the plateau on the whole curve, commit the final zip and its curve. ``algo="ppo_lstm"``: the LSTM pi_0
    (RecurrentPPO), committed beside the feed-forward one with the suffix ``-lstm``."""
    env_id = GAMES[game]["env"]
    label = _label(game, algo)
    folder = out / label
    cmd = _zoo_cmd(env_id, steps, folder, seed, eval_freq, eval_episodes, algo)
    segments = [_train_once(cmd, folder, game, algo, f"{label} pi_0")]
    if extend:
        more = folder / f"extend_{extend}"
        cmd = _zoo_cmd(env_id, extend, more, seed + 1, eval_freq, eval_episodes, algo) + ["-i", str(segments[0])]
        segments.append(_train_once(cmd, more, game, algo, f"{label} pi_0, {extend} more steps"))
    timesteps, returns = _curve(segments)
    record = {"game": game, "env": env_id, "algo": algo, "seed": seed}
    if extend:
        record["extended_by"] = extend
    mean, sem = _mean_sem(returns)
    return _commit(record, timesteps, mean, sem, segments[-1], label, force)


def continue_committed(
    game: str, steps: int, out: pathlib.Path, eval_freq: int, eval_episodes: int, force: bool = False, algo: str = "ppo"
) -> dict:
    """Continue ``game``'s committed pi_0 for ``steps`` more steps, append the evaluations to the curve in its JSON
    record, check the plateau on the whole curve and commit the result. Each continuation gets its own seed."""
    target = pretrained_zip(game, algo)
    if not target.is_file():
        raise FileNotFoundError(f"{target} is missing: train it first (scripts/pretrain_pi0.py --game {game})")
    record = json.loads(target.with_suffix(".json").read_text())
    curve = record["curve"]
    done = int(curve["timesteps"][-1])
    continuations = record.get("continuations", [])
    seed = int(record["seed"]) + 2 + len(continuations)  # seed + 1 was --extend's
    label = _label(game, algo)
    folder = out / f"{label}_from_{done}"
    cmd = _zoo_cmd(GAMES[game]["env"], steps, folder, seed, eval_freq, eval_episodes, algo) + ["-i", str(target)]
    final = _train_once(cmd, folder, game, algo, f"{label} pi_0 (committed, {done} steps), {steps} more steps")
    new_steps, returns = _curve([final], offset=done)
    # records written before continuations existed kept the means only: their standard errors are unknown (None)
    old_sem = [np.nan if value is None else value for value in curve.get("task_sem", [None] * len(curve["task_mean"]))]
    timesteps = np.concatenate([curve["timesteps"], new_steps])
    new_mean, new_sem = _mean_sem(returns)
    mean, sem = np.concatenate([curve["task_mean"], new_mean]), np.concatenate([old_sem, new_sem])
    record["continuations"] = continuations + [{"from_steps": done, "steps": steps, "seed": seed}]
    return _commit(record, timesteps, mean, sem, final, label, force)


def _commit(
    record: dict, timesteps: np.ndarray, mean: np.ndarray, sem: np.ndarray, zip_path: pathlib.Path, label: str, force: bool
) -> dict:
    """Check the plateau on the whole curve, plot it, and (if it plateaued, or ``force``) commit the zip and record."""
    check = plateau(timesteps, mean)
    record = {**record, "steps": int(timesteps[-1]), "plateau": check}
    record["curve"] = {
        "timesteps": timesteps.tolist(),
        "task_mean": mean.tolist(),
        "task_sem": [None if np.isnan(v) else v for v in sem.tolist()],
    }
    plot_curve(timesteps, mean, sem, check, ROOT / RESULTS_PAGES / IMAGES / f"pi0_{label}.png", f"{label} pi_0")
    if not check["plateaued"] and not force:
        raise RuntimeError(
            f"{record['game']}'s pi_0 has not plateaued ({check}): train longer (--steps, --extend, "
            "--continue-committed) or --force"
        )
    PRETRAINED_DIR.mkdir(parents=True, exist_ok=True)
    target = pretrained_zip(record["game"], record["algo"])
    with atomic_open(target, "wb") as file:  # a reader never sees half a zip
        file.write(zip_path.read_bytes())
    write_json_atomic(target.with_suffix(".json"), record)
    return record


def _curve(segments: list[pathlib.Path], offset: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The evaluations of a run and its continuations, one curve: each continuation counts its steps from zero
    (the zoo's ``-i`` resets the step count), so it is shifted by the steps before it (the first by ``offset``)."""
    timesteps, returns = [], []
    for zip_path in segments:
        evaluations = np.load(zip_path.parent / "evaluations.npz")
        timesteps.append(evaluations["timesteps"] + offset)
        returns.append(evaluations["results"])
        offset = int(timesteps[-1][-1])
    return np.concatenate(timesteps), np.concatenate(returns)


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--game", required=True, choices=sorted(GAMES))
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--eval-freq", type=int, default=12_500, help="steps between evaluations (over all envs)")
    parser.add_argument("--eval-episodes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "runs" / "pretrain")
    parser.add_argument("--extend", type=int, default=0, help="continue the finished run for this many more steps")
    parser.add_argument(
        "--continue-committed",
        type=int,
        default=0,
        metavar="STEPS",
        help="continue the committed zip for STEPS more steps (its JSON keeps the curve; repeatable)",
    )
    parser.add_argument("--force", action="store_true", help="commit the zip even if the curve has not plateaued")
    parser.add_argument("--algo", choices=["ppo", "ppo_lstm"], default="ppo", help="ppo_lstm: the LSTM pi_0 (RecurrentPPO)")
    args = parser.parse_args()
    if args.continue_committed:
        record = continue_committed(
            args.game, args.continue_committed, args.out, args.eval_freq, args.eval_episodes, args.force, args.algo
        )
    else:
        record = pretrain(
            args.game, args.steps, args.out, args.eval_freq, args.eval_episodes, args.seed, args.force, args.extend, args.algo
        )
    print(json.dumps(record["plateau"], indent=2))
    print(f"wrote {pretrained_zip(args.game, args.algo)} and its curve (docs/results/images/pi0_*.png)")
