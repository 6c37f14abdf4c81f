"""
``scripts/study_frontiers.py``: train, evaluate and summarise the trade-off frontiers (:mod:`sb3_rlhg.study.frontiers`),
here one run after the other, as a list of jobs for any scheduler (``--list``) or on Ray (``--backend ray``,
:mod:`sb3_rlhg.study.jobs`).

    .venv/bin/python scripts/study_frontiers.py --games Tag --seeds 0 1 2 3 4
    .venv/bin/python scripts/study_frontiers.py --games KAZ --alphas 2 --methods hre rlhg_gain
    .venv/bin/python scripts/study_frontiers.py --games Tag --retentions 0.95 0.9   # and the budget runs beside
    .venv/bin/python scripts/study_frontiers.py --games Tag --alphas --retentions 0.95 --steps 120000 \
        --out runs/budget_Tag_120k   # pi_0, PPO continued and the budget runs, all for 120,000 Stage II steps
    .venv/bin/python scripts/study_frontiers.py --games Overcooked-asymmetric_advantages --alphas --retentions 0.95 \
        --partner bc_pool --out runs/budget_pool   # the budget runs trained with a pool of BC clones
    .venv/bin/python scripts/study_frontiers.py --summarize-only --publish   # results/, docs/results/frontiers.md
    .venv/bin/python scripts/study_frontiers.py --games Tag Overcooked-cramped_room --alphas 0.5 1 2 4 8 32 128 \
        --retentions 0.95 0.9 --out runs/budget --summarize-only --publish budget   # results/budget.json alone

Writes ``<out>/frontiers.json`` and ``<out>/results.md`` (figures in ``<out>/images/``); ``--publish`` also writes
``results/frontiers.json``, ``results/summary.json`` (with the first study's games the frontiers did not run) and
``docs/results/frontiers.md`` (figures in ``docs/results/images/``), which links to ``docs/discussion/frontiers.md``.

With ``--retentions``, HRE and RLHG ``gain`` (those of ``--methods``) also train under each task budget
(``task_retention``, no alpha: :func:`~sb3_rlhg.study.frontiers.plan.budget_runs`); the summary then also writes
``<out>/budget.json`` and ``<out>/budget.md``, and ``--publish`` ``results/budget.json`` and
the page ``budget.md`` in ``docs/results/`` (:mod:`sb3_rlhg.study.frontiers.budget`); ``--publish budget`` writes
those alone, so that a budget measurement with its own sweep leaves the published frontiers as they are.
``--alphas`` with no value runs no fixed alpha. A summary reads the runs that were evaluated: each game's frontier
goes through the alphas of ``--alphas`` that it ran, so one summary covers games swept over different alphas.
"""

import argparse
import json
import pathlib

from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.study import jobs
from sb3_rlhg.study.frontiers import budget, page, plan, summary
from sb3_rlhg.study.publish import IMAGES, publish, write_page
from sb3_rlhg.study.runs import ROOT


def check_partner(games: list[str], partner: str) -> None:
    """``--partner``: a partner every game of ``games`` can play with (by name, as its env's ``partner``)."""
    import gymnasium as gym

    import wrappers  # noqa: F401  (registers the ids)
    from sb3_rlhg.study.runs import GAMES

    for game in games:
        try:
            gym.make(GAMES[game]["env"], partner=partner).close()
        except (ValueError, TypeError) as error:
            raise SystemExit(f"error: --partner {partner!r} does not fit {game}: {error}") from None


def check_pretrained(runs: list) -> None:
    """Every game's committed pi_0 is there (every continuation starts from it)."""
    for run in runs:
        if run.method == "pi_0" and not pathlib.Path(run.start).is_file():
            raise FileNotFoundError(f"{run.start} is missing: train it with scripts/pretrain_pi0.py --game {run.game}")


def publish_frontiers(frontiers: dict, runs: list, figures: list[pathlib.Path], root: pathlib.Path = ROOT) -> list:
    """``results/frontiers.json``, ``results/summary.json`` and ``docs/results/frontiers.md`` with its figures."""
    first_study_path = root / "results" / "summary_study1.json"
    first_study = json.loads(first_study_path.read_text()) if first_study_path.exists() else None
    summaries = {"frontiers.json": frontiers, "summary.json": summary.results_summary(frontiers, runs, first_study)}
    return publish(page.PAGE, page.page(frontiers, root / "results"), summaries, figures, root)


def main(argv: list[str] | None = None) -> None:
    """``scripts/study_frontiers.py``: train, evaluate and summarise the frontiers."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--games", nargs="+", choices=sorted(plan.FRONTIER_GAMES), default=sorted(plan.FRONTIER_GAMES))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--alphas", type=float, nargs="*", default=list(plan.ALPHAS))
    parser.add_argument(
        "--retentions",
        type=float,
        nargs="*",
        default=[],
        help=f"task budgets of the budget runs of {', '.join(plan.BUDGET_METHODS)} (the study's: "
        f"{' '.join(f'{r:g}' for r in plan.RETENTIONS)}); default none",
    )
    parser.add_argument("--methods", nargs="+", choices=sorted(plan.METHODS), default=list(plan.METHODS))
    parser.add_argument("--scale", type=float, default=1.0, help="multiply every step budget (smoke runs)")
    parser.add_argument(
        "--steps",
        type=int,
        default=None,
        help="Stage II steps of every trained run (PPO continued, fixed alpha, budget) in place of each game's; "
        "Stage I as the study's; not with --publish (the published runs are the study's own length)",
    )
    parser.add_argument(
        "--partner",
        default=None,
        help="train every run with this partner (and filler, where the YAML has one) in place of the YAML's, e.g. "
        "bc_pool on Overcooked; evaluated with the study's partners as ever; not with --publish",
    )
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "runs" / "frontiers")
    parser.add_argument("--summarize-only", action="store_true")
    parser.add_argument(
        "--publish",
        nargs="?",
        const="all",
        choices=["all", "budget"],
        help="write results/ and docs/results/frontiers.md (and the budget's); 'budget': the budget's alone",
    )
    jobs.add_arguments(parser)
    args = parser.parse_args(argv)
    if args.publish == "budget" and not args.retentions:
        parser.error("--publish budget needs --retentions (the budget runs to publish)")
    if args.steps is not None and args.steps <= 0:
        parser.error(f"--steps must be a positive number of Stage II steps, got {args.steps}")
    if args.steps is not None and args.publish:
        parser.error(f"--steps {args.steps} with --publish: the published runs train each game's own Stage II steps")
    if args.partner is not None and args.publish:
        parser.error(f"--partner {args.partner} with --publish: the published runs train with the YAML's partners")
    runs = plan.plan(args.games, args.seeds, tuple(args.alphas), tuple(args.methods), tuple(args.retentions), args.steps)
    if args.partner is not None:
        check_partner(args.games, args.partner)
    runs = plan.with_partner(runs, args.partner)
    if not (args.list or args.summarize_only):
        check_pretrained(runs)
    if not jobs.dispatch(plan.jobs(runs, args.out, args.scale), args):
        return
    frontiers = summary.frontier_summary(args.out, runs)
    write_json_atomic(args.out / "frontiers.json", frontiers)
    write_page(args.out / "results.md", page.page(frontiers, ROOT / "results"))
    print(f"wrote {args.out / 'frontiers.json'} and {args.out / 'results.md'}")
    budgets = budget.budget_summary(args.out, runs, frontiers) if args.retentions else None
    budget_figures = [] if budgets is None else budget.figures(args.out, budgets)
    if budgets is not None:
        write_json_atomic(args.out / "budget.json", budgets)
        write_page(args.out / "budget.md", budget.page(budgets, ROOT / "results"))
        print(f"wrote {args.out / 'budget.json'} and {args.out / 'budget.md'}")
    if args.publish:
        written = []
        if args.publish == "all":
            written += publish_frontiers(frontiers, runs, sorted((args.out / IMAGES).glob("frontier_*.png")), ROOT)
        if budgets is not None:
            kept = budget.keep_published(budgets, ROOT / "results" / "budget.json")
            if kept:
                print(f"kept the published entries of {', '.join(kept)} (no runs of them in this summary)")
            budget_figures = budget.figures(args.out, budgets, frontiers)  # with the published sweeps it took
            page_text = budget.page(budgets, ROOT / "results")
            written += publish(budget.PAGE, page_text, {"budget.json": budgets}, budget_figures, ROOT)
        print("published " + ", ".join(str(path.relative_to(ROOT)) for path in written))
