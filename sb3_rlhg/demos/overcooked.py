"""Clone the 2019 Overcooked human trials into partners, by Carroll et al.'s protocol: ``BC`` and ``H_proxy``.

    python scripts/clone_overcooked_humans.py --layout cramped_room --out-dir runs/overcooked_clones

The clones of every layout built with the defaults are committed (package data): ``--layout all --out-dir
wrappers/overcooked/models`` rebuilds them (the same seed gives the same weights and report on one machine; another
CPU's float kernels can move the weights in the last digits), and the env
plays with them by name (``partner="bc"`` / ``"h_proxy"``, see :class:`wrappers.overcooked.OvercookedGame`).

For each layout: every human trial is replayed through ``rlhg/Overcooked-<layout>-v0``'s game (an
error if one does not replay exactly) and turned into demonstrations of both seats (pooled: the
observations are player-centric, so a clone plays either seat); ``BC`` is behaviour-cloned from the
train trials (the partner to train AI agents with) and ``H_proxy`` from the test trials (the partner to
evaluate them with, never trained against). Written to ``<out-dir>/<layout>/``: ``bc.zip``,
``h_proxy.zip`` (``PolicyPartner.load`` reads them) and ``report.json`` (written atomically; its
``path`` entries are relative to its folder), which holds, for each clone,
the action agreement on held-out trials of its own split (an episode-wise split) and on all trials of
the other split, and the soups per episode of BC+BC and BC+H_proxy playing together (sampling their
actions, ``--episodes`` episodes of ``--horizon`` steps), beside the humans' own rate.

Plain cross-entropy is the default, as in Carroll et al.; ``--class-weights balanced`` weights actions
by inverse frequency (the data is 58 % "stay"), which lowers agreement but makes clones that stand still
less and cook more (see the report). The self-play in the report is played as the env plays the clones:
sampling and unblocking when stuck (``--stuck-time``, 3 as in 2019; 0 turns it off).

``--recipe 2019`` trains as Carroll et al.'s ``bc_experiments.py`` did (human_aware_rl): learning rate 1e-3,
Adam epsilon 1e-8, minibatches of 64, a fixed number of epochs per layout (:data:`EPOCHS_2019`) with the final
weights kept (no early stopping), 15 % held out; the default recipe (``ours``) is learning rate 3e-3, minibatches
of 256, early stopping on the validation loss (patience 15) with the best epoch's weights, 20 % held out.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

LAYOUTS = ("cramped_room", "asymmetric_advantages", "coordination_ring", "random0", "random3")
#: ``run_all_bc_experiments``'s epochs per layout (its simple, unident_s, random1, random0, random3)
EPOCHS_2019 = {"cramped_room": 100, "asymmetric_advantages": 120, "coordination_ring": 120, "random0": 90, "random3": 110}
#: the training settings of each recipe (``None``: per layout, :data:`EPOCHS_2019`)
RECIPES = {
    "ours": {"learning_rate": 3e-3, "batch_size": 256, "keep": "best", "val_fraction": 0.2, "adam_eps": None},
    "2019": {"learning_rate": 1e-3, "batch_size": 64, "keep": "last", "val_fraction": 0.15, "adam_eps": 1e-8},
}


def _agreement(policy: Any, demos: Any) -> float:
    import torch as th

    with th.no_grad():
        logits = policy.get_distribution(th.as_tensor(demos.observations)).distribution.logits
    return float((logits.argmax(dim=1).numpy() == demos.actions).mean())


def _recipe(layout: str, args: argparse.Namespace) -> tuple[dict[str, Any], int, dict[str, Any]]:
    """The recipe's training settings with the command line's overrides, the (maximum) epochs, and both as reported."""
    recipe = dict(RECIPES[args.recipe])
    for key in ("learning_rate", "batch_size", "val_fraction"):
        if getattr(args, key) is not None:
            recipe[key] = getattr(args, key)
    epochs = args.epochs if args.epochs is not None else (EPOCHS_2019[layout] if args.recipe == "2019" else 200)
    return recipe, epochs, {"recipe": args.recipe, **recipe, "n_epochs": epochs, "patience": args.patience}


def _train_clone(
    layout: str, name: str, own: str, other: str, demos: dict, seed: int, args: argparse.Namespace, with_seed: bool = False
) -> dict[str, Any]:
    """Behaviour-clone the ``own`` split's demonstrations with ``seed``, save ``<out-dir>/<layout>/<name>.zip`` and
    return its report entry (agreement on held-out ``own`` seat-episodes and on all ``other`` trials)."""
    from sb3_rlhg.demos.cloning import behaviour_clone, save_clone

    recipe, epochs, training = _recipe(layout, args)
    result = behaviour_clone(
        demos[own],
        net_arch=[int(x) for x in args.net_arch.split(",")],
        n_epochs=epochs,
        patience=args.patience,
        class_weights=None if args.class_weights == "none" else "balanced",
        seed=seed,
        progress_bar=not args.no_progress,
        **recipe,
    )
    path = save_clone(args.out_dir / layout / f"{name}.zip", result)
    summary = result.summary()
    entry = {
        "trained_on": own,
        **({"seed": seed} if with_seed else {}),
        "n_train_episodes": summary["n_train_episodes"],
        "n_val_episodes": summary["n_val_episodes"],
        "val_accuracy": summary["val_accuracy"],
        "val_balanced_accuracy": summary["val_balanced_accuracy"],
        f"{other}_accuracy": _agreement(result.policy, demos[other]),
        "best_epoch": summary["best_epoch"],
        "training": training,
        # relative to report.json's folder, so a committed report holds no machine's paths
        "path": path.name,
    }
    print(
        f"[{layout}] {name}: trained on {own} ({summary['n_train_episodes']} seat-episodes), "
        f"held-out agreement {summary['val_accuracy']:.3f} on {summary['n_val_episodes']} {own} seat-episodes, "
        f"{entry[f'{other}_accuracy']:.3f} on all {other} trials -> {path}"
    )
    return entry


def clone_layout(layout: str, args: argparse.Namespace) -> dict[str, Any]:
    """Build, save and evaluate BC and H_proxy for one layout; return the report."""
    import numpy as np

    from sb3_rlhg.demos.overcooked_trials import load_trials, pool_seats, trials_to_demonstrations
    from sb3_rlhg.files import write_json_atomic
    from wrappers.overcooked import play_pair
    from wrappers.overcooked.partner import ClonePartner

    start = time.perf_counter()
    out_dir = args.out_dir / layout
    out_dir.mkdir(parents=True, exist_ok=True)
    settings = {"observation": args.observation, "counter_goals": args.counter_goals}
    demos, trials = {}, {}
    for split in ("train", "test"):
        trials[split] = load_trials(split, layout, path=getattr(args, f"{split}_data"))[: args.trials]
        per_seat = trials_to_demonstrations(trials[split], max_cycles=args.horizon, **settings)
        demos[split] = pool_seats(per_seat)
        if args.save_demos:
            for seat, seat_demos in per_seat.items():
                seat_demos.save(out_dir / f"demos_{split}_{seat}.npz")
    report: dict[str, Any] = {"layout": layout, "settings": {**settings, "horizon": args.horizon}, "clones": {}}
    for split, trial_list in trials.items():
        scores = np.array([t.score for t in trial_list])
        steps = np.array([t.n_steps for t in trial_list])
        report[f"humans_{split}"] = {
            "n_trials": len(trial_list),
            "replayed_exactly": len(trial_list),  # trials_to_demonstrations raises otherwise
            "score_mean": float(scores.mean()),
            "soups_per_horizon": float((scores / 5 / steps).mean() * args.horizon),
        }
    paths = {}
    for name, own, other in (("bc", "train", "test"), ("h_proxy", "test", "train")):
        report["clones"][name] = _train_clone(layout, name, own, other, demos, args.seed, args)
        paths[name] = out_dir / report["clones"][name]["path"]
    for pair in (("bc", "bc"), ("bc", "h_proxy")):
        players = {
            seat: ClonePartner.load(str(paths[name]), deterministic=False, stuck_time=args.stuck_time)
            for seat, name in zip(("player_0", "player_1"), pair, strict=True)
        }
        played = play_pair(layout, players, n_episodes=args.episodes, seed=args.seed, max_cycles=args.horizon, **settings)
        soups = played["soups"]
        key = "+".join(pair)
        report[key] = {
            "soups_mean": float(soups.mean()),
            "soups_std": float(soups.std()),
            "episodes": args.episodes,
            "stuck_time": args.stuck_time,
        }
        print(
            f"[{layout}] {key}: {soups.mean():.2f} +- {soups.std():.2f} soups per {args.horizon}-step episode "
            f"over {args.episodes} episodes (humans: {report['humans_test']['soups_per_horizon']:.2f})"
        )
    write_json_atomic(out_dir / "report.json", report)
    print(f"[{layout}] done in {time.perf_counter() - start:.0f} s -> {out_dir / 'report.json'}")
    return report


class CloneReportError(ValueError):
    """The clones a report describes were built with other settings than the ones given to add to them."""


def add_bc_seeds(layout: str, args: argparse.Namespace) -> dict[str, Any]:
    """Train BC again from the train trials with each seed of ``args.add_bc_seeds`` (``bc_seed<k>.zip``, the
    members of a partner pool) beside the clones in ``<out-dir>/<layout>/``, and add them to its report."""
    import json

    from sb3_rlhg.demos.overcooked_trials import load_trials, pool_seats, trials_to_demonstrations
    from sb3_rlhg.files import write_json_atomic

    report_path = args.out_dir / layout / "report.json"
    if not report_path.is_file():
        raise FileNotFoundError(f"--add-bc-seeds adds to {report_path}, which does not exist: build the clones first")
    report = json.loads(report_path.read_text())
    settings = {"observation": args.observation, "counter_goals": args.counter_goals}
    built = {key: report["settings"][key] for key in settings}
    if built != settings:
        raise CloneReportError(f"{report_path} was built with {built}, not {settings}: pass the same settings")
    demos = {}
    for split in ("train", "test"):
        trials = load_trials(split, layout, path=getattr(args, f"{split}_data"))[: args.trials]
        demos[split] = pool_seats(trials_to_demonstrations(trials, max_cycles=args.horizon, **settings))
    for seed in args.add_bc_seeds:
        report["clones"][f"bc_seed{seed}"] = _train_clone(layout, f"bc_seed{seed}", "train", "test", demos, seed, args, True)
    write_json_atomic(report_path, report)
    return report


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--layout", nargs="+", default=["cramped_room"], help=f"layouts, or 'all' ({', '.join(LAYOUTS)})")
    parser.add_argument("--out-dir", type=Path, default=Path("runs/overcooked_clones"))
    parser.add_argument("--observation", default="featurized", choices=["featurized", "lossless"])
    parser.add_argument("--counter-goals", action="store_true", help="let the features see objects on counters")
    parser.add_argument("--horizon", type=int, default=400, help="steps per self-play episode")
    parser.add_argument("--episodes", type=int, default=10, help="self-play episodes per pair")
    parser.add_argument("--net-arch", default="64,64", help="hidden layer sizes, comma-separated")
    parser.add_argument("--recipe", default="ours", choices=list(RECIPES), help="training settings (see above)")
    parser.add_argument("--learning-rate", type=float, default=None, help="overrides the recipe's")
    parser.add_argument("--batch-size", type=int, default=None, help="overrides the recipe's")
    parser.add_argument("--epochs", type=int, default=None, help="(maximum) epochs (default: 200, or 2019's per layout)")
    parser.add_argument("--patience", type=int, default=15, help="early stopping patience (epochs; recipe 'ours')")
    parser.add_argument("--val-fraction", type=float, default=None, help="fraction of seat-episodes held out")
    parser.add_argument("--stuck-time", type=int, default=3, help="the report's self-play unblocks when stuck (0: off)")
    parser.add_argument("--class-weights", default="none", choices=["none", "balanced"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--train-data", type=Path, default=None, help="clean_train_trials.pickle (default: the package's)")
    parser.add_argument("--test-data", type=Path, default=None, help="clean_test_trials.pickle (default: the package's)")
    parser.add_argument("--trials", type=int, default=None, help="use only the first N trials of each split (quick checks)")
    parser.add_argument(
        "--add-bc-seeds",
        type=int,
        nargs="+",
        default=None,
        help="only train BC again with these seeds (bc_seed<k>.zip, a partner pool's members) and add them to the "
        "report of the clones already in --out-dir",
    )
    parser.add_argument("--save-demos", action="store_true", help="also write the demonstrations (.npz, per split and seat)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    layouts = list(LAYOUTS) if args.layout == ["all"] else args.layout
    unknown = [layout for layout in layouts if layout not in LAYOUTS]
    if unknown:
        parser.error(f"unknown layout(s) {unknown}: expected 'all' or some of {list(LAYOUTS)}")

    import torch as th

    th.set_num_threads(1)
    from sb3_rlhg.demos.overcooked_trials import HumanDataError

    try:
        build = clone_layout if args.add_bc_seeds is None else add_bc_seeds
        return {layout: build(layout, args) for layout in layouts}
    except (HumanDataError, FileNotFoundError, CloneReportError) as error:
        raise SystemExit(f"error: {error}") from error
