"""
The slow learning checks, run outside the test suite: the full pipeline (PPO pretraining with the
partner, RLHG Stage I + II, HRE) on several seeds, with the spread, against the issue's targets:
RLHG's human return >= 1.3x the pretrained PPO's with task return >= 0.95x.

    .venv/bin/python scripts/benchmark_learning.py                    # CoinShare, 5 seeds
    .venv/bin/python scripts/benchmark_learning.py --game Tag --seeds 0 1 2

Writes ``runs/benchmark_<game>/summary.json`` and a PNG beside it.
"""

import argparse
import json
import pathlib
import platform
import time

import matplotlib
import numpy as np
import torch as th

import wrappers  # noqa: F401  (registers rlhg/Tag-v0)
from sb3_rlhg.experiment import (
    QUICKSTART_CONFIGS,
    format_table,
    games_of,
    pipeline_from_zoo_configs,
    pretrain_and_finetune,
    summarize,
)
from sb3_rlhg.plotting import plot_agent_comparison

matplotlib.use("Agg")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--game", choices=sorted(games_of()), default="CoinShare")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--eval-episodes", type=int, default=200)
    parser.add_argument("--out", type=pathlib.Path, default=None)
    args = parser.parse_args()
    th.set_num_threads(1)
    out = args.out or pathlib.Path(f"runs/benchmark_{args.game}")
    game = pipeline_from_zoo_configs(QUICKSTART_CONFIGS, games_of()[args.game])

    start = time.time()
    results = []
    for seed in args.seeds:
        results.append(
            pretrain_and_finetune(
                game["make_env"],
                seed,
                pretrain_timesteps=game["pretrain_timesteps"],
                finetune_timesteps=game["finetune_timesteps"],
                primitive_value_timesteps=game["primitive_value_timesteps"],
                eval_episodes=args.eval_episodes,
                ppo_kwargs=game["ppo_kwargs"],
                rlhg_kwargs=game["rlhg_kwargs"],
                hre_kwargs=game["hre_kwargs"],
                out_dir=out / "models",
            )
        )
        per_seed = {name: (r.task.mean(), r.human.mean()) for name, r in results[-1].returns.items()}
        print(f"seed {seed}: " + "  ".join(f"{n} task {t:.2f} human {h:.2f}" for n, (t, h) in per_seed.items()), flush=True)
    summary = summarize(results, reference="ppo_pretrained")  # its targets are ratios to pi_0
    print(format_table(summary, len(results), reference="ppo_pretrained"))
    rlhg = summary["rlhg"]
    checks = {
        "rlhg human return >= 1.3x pretrained (mean over seeds)": rlhg["human_ratio_mean"] >= 1.3,
        "rlhg task return >= 0.95x pretrained (mean over seeds)": rlhg["task_ratio_mean"] >= 0.95,
        "rlhg task return >= 0.95x pretrained (every seed)": rlhg["task_ratio_min"] >= 0.95,
        "rlhg human return >= hre's (mean over seeds)": rlhg["human_mean"] >= summary["hre"]["human_mean"],
    }
    for check, passed in checks.items():
        print(f"{'PASS' if passed else 'FAIL'}  {check}")
    explained = [r.primitive_value_explained_variance for r in results]
    elapsed = time.time() - start
    out.mkdir(parents=True, exist_ok=True)
    record = {
        "game": args.game,
        "seeds": args.seeds,
        "eval_episodes": args.eval_episodes,
        "budgets": {k: game[k] for k in ("pretrain_timesteps", "finetune_timesteps", "primitive_value_timesteps")},
        "ppo_kwargs": game["ppo_kwargs"],
        "agents": summary,
        "checks": checks,
        "primitive_value_explained_variance": explained,
        "per_seed": {
            name: {
                "task": [float(r.returns[name].task.mean()) for r in results],
                "human": [float(r.returns[name].human.mean()) for r in results],
            }
            for name in results[0].returns
        },
        "machine": f"{platform.machine()}, {platform.python_version()}, torch {th.__version__}, 1 torch thread",
        "seconds": round(elapsed),
    }
    (out / "summary.json").write_text(json.dumps(record, indent=2))
    plot_agent_comparison(results, out / "comparison.png", title=f"{args.game}: {len(results)} seeds")
    print(f"V_phi explained variance per seed: {np.round(explained, 3).tolist()}; {elapsed:.0f} s; wrote {out}")


if __name__ == "__main__":
    main()
