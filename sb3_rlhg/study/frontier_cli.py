"""
``scripts/study_frontiers.py``: train, evaluate and summarise study v2's trade-off frontiers
(:mod:`sb3_rlhg.study.tradeoff`), here one run after the other, as a list of jobs for any scheduler (``--list``) or
on Ray (``--backend ray``, :mod:`sb3_rlhg.study.jobs`).
"""

import argparse
import json
import pathlib

from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.study import frontier, jobs
from sb3_rlhg.study.runs import ROOT
from sb3_rlhg.study.tradeoff import FIRST_STUDY_SUMMARY, FRONTIER_GAMES, pretrained_zip, results_summary, summarize


def check_pretrained(games: list[str]) -> None:
    """Every game's committed pi_0 is there (every continuation starts from it)."""
    for game in games:
        zip_path = pretrained_zip(game)
        if not zip_path.is_file():
            raise FileNotFoundError(f"{zip_path} is missing: train it with scripts/pretrain_pi0.py --game {game}")


def run_all(
    games: list[str],
    seeds: list[int],
    out: pathlib.Path,
    scale: float,
    alphas: tuple[float, ...],
    methods: tuple[str, ...] = tuple(frontier.METHODS),
) -> None:
    """Train and evaluate every run here, one after the other (resumable: finished runs and evaluations are skipped)."""
    check_pretrained(games)
    for job in jobs.frontier_jobs(games, seeds, out, scale, alphas, methods)[0]:
        jobs.run_job(job)


def main() -> None:
    """``scripts/study_frontiers.py``: train, evaluate and summarise the frontiers."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--games", nargs="+", choices=sorted(FRONTIER_GAMES), default=sorted(FRONTIER_GAMES))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--alphas", type=float, nargs="+", default=list(frontier.ALPHAS))
    parser.add_argument("--methods", nargs="+", choices=sorted(frontier.METHODS), default=list(frontier.METHODS))
    parser.add_argument("--scale", type=float, default=1.0, help="multiply every step budget (smoke runs)")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "runs" / "frontiers")
    parser.add_argument("--summarize-only", action="store_true")
    parser.add_argument("--publish", action="store_true", help="copy the summary to results/ and docs/results.md")
    jobs.add_arguments(parser)
    args = parser.parse_args()
    alphas = tuple(args.alphas)
    phases = jobs.frontier_jobs(args.games, args.seeds, args.out, args.scale, alphas, tuple(args.methods))
    if not (args.list or args.summarize_only):
        check_pretrained(args.games)
    if not jobs.dispatch(phases, args):
        return
    summary = summarize(args.out, args.games, args.seeds, alphas)
    print(f"wrote {args.out / 'frontiers.json'} and {args.out / 'results.md'}")
    if args.publish:
        import shutil

        shutil.copy(args.out / "frontiers.json", ROOT / "results" / "frontiers.json")
        first_study = json.loads(FIRST_STUDY_SUMMARY.read_text()) if FIRST_STUDY_SUMMARY.exists() else None
        write_json_atomic(ROOT / "results" / "summary.json", results_summary(summary, first_study))
        shutil.copy(args.out / "results.md", ROOT / "docs" / "results.md")
        for png in args.out.glob("frontier_*.png"):
            shutil.copy(png, ROOT / "docs" / png.name)
        print("published to results/frontiers.json, results/summary.json, docs/results.md and docs/frontier_*.png")
