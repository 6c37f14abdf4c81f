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
    .venv/bin/python scripts/study.py --list                   # one resumable command per run (any scheduler)
    .venv/bin/python scripts/study.py --backend ray --ray-address auto   # the same runs on a Ray cluster
    .venv/bin/python scripts/study.py --games Overcooked-cramped_room Overcooked-coordination_ring --ablations-on ""

Writes ``<out>/summary.json`` (IQM and 95 % stratified-bootstrap CIs over seeds, with rliable) and
``<out>/results.md`` with the tables and plots; ``--publish`` also copies them to ``results/summary_study1.json``
and ``docs/results_study1.md`` (study v2, ``scripts/study_frontiers.py``, writes ``results/summary.json``).
"""

import argparse
import pathlib
import shutil

from sb3_rlhg.study import jobs
from sb3_rlhg.study.runs import GAMES, ROOT, ensure_clones
from sb3_rlhg.study.summary import summarize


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
    jobs.add_arguments(parser)
    args = parser.parse_args()
    for game in args.games:
        ensure_clones(game)
    ablations_on = args.ablations_on or None
    phases = jobs.first_study_jobs(
        args.games, args.seeds, args.out, args.scale, args.eval_episodes, ablations_on, args.ablation_seeds
    )
    if not jobs.dispatch(phases, args):
        return
    summarize(args.out, args.games, args.seeds, args.ablations_on or None, args.ablation_seeds)
    print(f"wrote {args.out / 'summary.json'} and {args.out / 'results.md'}")
    if args.publish:
        (ROOT / "results").mkdir(exist_ok=True)
        (ROOT / "docs").mkdir(exist_ok=True)
        shutil.copy(args.out / "summary.json", ROOT / "results" / "summary_study1.json")
        shutil.copy(args.out / "results.md", ROOT / "docs" / "results_study1.md")
        for png in args.out.glob("*.png"):
            shutil.copy(png, ROOT / "docs" / png.name)
