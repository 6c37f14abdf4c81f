"""The benchmark's page (``docs/overcooked_benchmark.md``): 2019's cell, ours and the ratio with its 95 % CI, per cell.

The tables are written from ``results/overcooked_benchmark.json``; the explanation of the cells that differ is
:data:`NOTES` (measured figures, kept here beside the code that measured them).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sb3_rlhg.study.overcooked import reference
from sb3_rlhg.study.overcooked.training import base_pairing, pi0_curve_image

TARGET = 0.15  # BC+H_proxy within 15 % of 2019's mean of the two seats

HEADER = """# Overcooked against Carroll et al. 2019: BC+H_proxy and human+human

Written by `scripts/overcooked_benchmark.py` (`sb3_rlhg/study/overcooked/`) from
`results/overcooked_benchmark.json`. Reward per 400-step episode, 20 a soup. 2019's cells are read from the result
pickles of HumanCompatibleAI/human_aware_rl (`sb3_rlhg/study/overcooked/reference.py` holds them with their source).
The layouts are named as the env ids name them (`random0` = forced_coordination, `random3` = counter_circuit).

How a BC+H_proxy cell is played, as 2019 played it: one BC clone (train split) and one H_proxy clone (test split),
both sampling their actions; `seat0` is 100 games with BC as player 0, `seat1` 100 games with BC as player 1; 2019's
own cell is one pair of models too (not 5 seeds: `best_bc_models_performance.pickle` holds one mean and standard
error per seat). Our CI is a percentile bootstrap over the games; the ratio's CI also draws 2019's mean from a
normal with its published standard error. `wall s` is a job's wall time (both seats) on this machine's 2 cores,
shared with other work: the 1-minute load average (4-13 during these runs) is in the JSON beside each job.
"""


def _fmt_ci(ci: list[float], digits: int = 1) -> str:
    return f"[{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _ratio(entry: dict[str, Any]) -> str:
    r = entry["ratio"]
    return f"{r['ratio']:.2f} {_fmt_ci(r['ci'], 2)}"


def bc_table(results: dict[str, Any], variant: str) -> list[str]:
    block = results.get("variants", {}).get(variant, {})
    rows = [
        f"### `{variant}`: {block.get('description', '')}",
        "",
        "| layout | 2019 seat0 / seat1 | ours seat0 | ours seat1 | ratio seat0 | ratio seat1 "
        "| 2019 mean of seats | ours mean of seats | ratio (95 % CI) | within 15 % | wall s |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    hits = 0
    measured = 0
    for layout in reference.OLD_NAMES:
        entry = block.get("layouts", {}).get(layout, {}).get("bc+h_proxy")
        ref = reference.BC_H_PROXY[layout]
        ref_mean = reference.reference_cell(layout, "bc+h_proxy")[0]
        if entry is None:
            rows.append(f"| {layout} | {ref['seat0'][0]} / {ref['seat1'][0]} | not run | | | | {ref_mean:.2f} | | | | |")
            continue
        measured += 1
        both = entry["mean_of_seats"]
        within = abs(both["ratio"]["ratio"] - 1) <= TARGET
        hits += within
        rows.append(
            f"| {layout} | {ref['seat0'][0]} / {ref['seat1'][0]} "
            f"| {entry['seat0']['mean']:.1f} {_fmt_ci(entry['seat0']['ci'])} "
            f"| {entry['seat1']['mean']:.1f} {_fmt_ci(entry['seat1']['ci'])} "
            f"| {_ratio(entry['seat0'])} | {_ratio(entry['seat1'])} "
            f"| {ref_mean:.2f} | {both['mean']:.1f} | {_ratio(both)} | {'yes' if within else 'no'} "
            f"| {entry['wall_seconds']:.0f} |"
        )
    rows += ["", f"Within 15 % of 2019's mean of the two seats: {hits} of {measured} layouts measured.", ""]
    return rows


def human_table(results: dict[str, Any]) -> list[str]:
    rows = [
        "## human+human",
        "",
        "The 2019 human-human trials as overcooked-ai 1.1.0 ships them (both splits), reward in each round's first 400 "
        "steps. 2019's figure (`hh_performance.pickle`) kept the rounds whose first 400 steps reach a third of a "
        "per-layout minimum (`min_hh_rew_per_scenario` / 3); the package's trials were filtered on the whole round.",
        "",
        "| layout | 2019 | ours, all trials | ratio | ours, 2019's filter | ratio | trials (all / filtered) |",
        "|---|---|---|---|---|---|---|",
    ]
    for layout in reference.OLD_NAMES:
        entry = results.get("human+human", {}).get(layout)
        ref = reference.HUMAN_HUMAN[layout]
        if entry is None:
            rows.append(f"| {layout} | {ref[0]:.1f} | not run | | | | |")
            continue
        every, filtered = entry["variants"]["first_400_steps"], entry["variants"]["first_400_steps_2019_filter"]
        rows.append(
            f"| {layout} | {ref[0]:.1f} ± {ref[1]:.1f} | {every['mean']:.1f} {_fmt_ci(every['ci'])} | {_ratio(every)} "
            f"| {filtered['mean']:.1f} {_fmt_ci(filtered['ci'])} | {_ratio(filtered)} "
            f"| {every['games']} / {filtered['games']} |"
        )
    return [*rows, ""]


def seed_table(results: dict[str, Any]) -> list[str]:
    spread = results.get("seed_spread", {})
    if not spread:
        return []
    rows = [
        "### Over training seeds: the committed clones' recipe, seed 0 (committed) and seeds 1-3 where measured",
        "",
        "Each seed trains its own BC and H_proxy (`scripts/clone_overcooked_humans.py --seed N`, not committed); 100 "
        "games per seat each, in the order seed 0, 1, 2, 3 (`seed_spread` in the JSON names them). The CI resamples "
        "seeds, then games.",
        "",
        "| layout | 2019 mean of seats | each seed's mean of seats | mean over seeds (95 % CI) | ratio (95 % CI) "
        "| within 15 % |",
        "|---|---|---|---|---|---|",
    ]
    hits = 0
    for layout, row in spread.items():
        within = abs(row["ratio"]["ratio"] - 1) <= TARGET
        hits += within
        seeds = ", ".join(f"{v:.1f}" for v in row["per_seed"].values())
        rows.append(
            f"| {layout} | {reference.reference_cell(layout, 'bc+h_proxy')[0]:.2f} | {seeds} "
            f"| {row['mean']:.1f} {_fmt_ci(row['ci'])} | {_ratio(row)} | {'yes' if within else 'no'} |"
        )
    return [*rows, "", f"Within 15 % over seeds: {hits} of {len(spread)} layouts measured.", ""]


#: pairing -> (its name on the page, the target: ``(low, high)`` bounds on the ratio of the mean of the seats)
PPO_PAIRINGS = {
    "ppo_bc+h_proxy": ("PPO_BC+H_proxy", (0.9, None)),
    "ppo_sp+h_proxy": ("PPO_SP+H_proxy", (0.8, 1.2)),
    "ppo_hp+h_proxy": ("PPO_Hp+H_proxy (ceiling)", (None, None)),
}
CURVES_IMAGE = "images/overcooked_ppo_curves.png"


def _meets(ratio: float, bounds: tuple[float | None, float | None]) -> str:
    low, high = bounds
    if low is None and high is None:
        return ""
    return "yes" if (low is None or ratio >= low) and (high is None or ratio <= high) else "no"


def ppo_tables(results: dict[str, Any]) -> list[str]:
    cells = results.get("ppo", {}).get("layouts", {})
    if not cells:
        return []
    lines = [
        "## PPO agents with H_proxy",
        "",
        "Each PPO agent plays 100 games in each seat with H_proxy (both sampling; H_proxy unblocks when stuck, the agent "
        "does not, as in 2019), on fresh seeds. A cell is the mean over training seeds of each seed's mean; its CI "
        "resamples seeds, then games (hierarchical bootstrap); 2019's cell is the mean of their 5 seeds, and the "
        "ratio's CI draws it from a normal with the standard error of those 5. How the agents were trained: "
        "`sb3_rlhg/study/overcooked/training.py` and the costs below.",
        "",
    ]
    for pairing, (name, bounds) in PPO_PAIRINGS.items():
        rows = [r for r in reference.OLD_NAMES if pairing in cells.get(r, {})]
        if not rows:
            continue
        lines += [
            f"### {name}",
            "",
            "| layout | seeds | 2019 seat0 / seat1 | ours seat0 | ours seat1 | ratio seat0 | ratio seat1 "
            "| 2019 mean of seats | ours mean of seats | ratio (95 % CI) | target met |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        hits = 0
        for layout in rows:
            entry = cells[layout][pairing]
            ref0, ref1 = (reference.reference_cell(layout, pairing, seat)[0] for seat in ("seat0", "seat1"))
            both = entry["mean_of_seats"]
            met = _meets(both["ratio"]["ratio"], bounds)
            hits += met == "yes"
            lines.append(
                f"| {layout} | {both['seeds']} | {ref0:.1f} / {ref1:.1f} "
                f"| {entry['seat0']['mean']:.1f} {_fmt_ci(entry['seat0']['ci'])} "
                f"| {entry['seat1']['mean']:.1f} {_fmt_ci(entry['seat1']['ci'])} "
                f"| {_ratio(entry['seat0'])} | {_ratio(entry['seat1'])} "
                f"| {reference.reference_cell(layout, pairing)[0]:.1f} | {both['mean']:.1f} {_fmt_ci(both['ci'])} "
                f"| {_ratio(both)} | {met} |"
            )
        low, high = bounds
        if low is not None or high is not None:
            target = f"ratio >= {low}" if high is None else f"ratio in [{low}, {high}]"
            lines += ["", f"Target ({target} on the mean of the seats): {hits} of {len(rows)} layouts measured."]
        lines.append("")
    return lines


def _plateau(check: dict[str, Any] | None) -> str:
    if not check:
        return "n/a"
    return f"{check['relative_gain']:+.1%} ({'plateaued' if check['plateaued'] else 'still rising'})"


def variant_table(results: dict[str, Any]) -> list[str]:
    """The PPO variants (``--train-variant``), beside the recipe's cell of the same layout."""
    cells = results.get("ppo", {}).get("layouts", {})
    rows = [(layout, name, entry) for layout, row in cells.items() for name, entry in row.items() if name not in PPO_PAIRINGS]
    if not rows:
        return []
    lines = [
        "### Variants of the recipe",
        "",
        "| layout | variant | seeds | steps | ours seat0 / seat1 | mean of seats (95 % CI) | ratio (95 % CI) "
        "| the recipe's ratio | plateau (last quarter against the one before) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    trained = results.get("ppo", {}).get("training", {})
    for layout, name, entry in sorted(rows):
        rest, base = name.split("+")[0], base_pairing(name)
        recipe = cells[layout].get(base, {}).get("mean_of_seats")
        runs = trained.get(rest, {}).get(layout, {})
        steps = ", ".join(f"{run['steps']:,}" for run in runs.values())
        gains = ", ".join("n/a" if run["relative_gain"] is None else f"{run['relative_gain']:+.1%}" for run in runs.values())
        both = entry["mean_of_seats"]
        lines.append(
            f"| {layout} | `{rest}` | {both['seeds']} | {steps} | {entry['seat0']['mean']:.1f} / {entry['seat1']['mean']:.1f} "
            f"| {both['mean']:.1f} {_fmt_ci(both['ci'])} | {_ratio(both)} | {_ratio(recipe) if recipe else 'n/a'} | {gains} |"
        )
    return [*lines, ""]


def pi0_table(results: dict[str, Any], pretrained: Path) -> list[str]:
    """The committed pi_0 of each layout: seed 0's PPO_BC (continued where its curve had not plateaued)."""
    lines = [
        "## The committed pi_0s (`zoo_configs/pretrained/rlhg-Overcooked-<layout>-v0.zip`)",
        "",
        "Seed 0's PPO_BC of each layout, committed by `--commit-pi0` once its curve passes the plateau check of "
        "`scripts/pretrain_pi0.py` (on its own curve, or on its seeds' mean curve); where it had not, it was continued "
        "(`--extend`) and the continued agent is committed, scored here with H_proxy as the table's agents are.",
        "",
        "| layout | steps | plateau check | H_proxy seat0 / seat1 | mean of seats (95 % CI) | ratio to 2019's PPO_BC |",
        "|---|---|---|---|---|---|",
    ]
    extended = results.get("ppo", {}).get("extended", {}).get("ppo_bc", {})
    cells = results.get("ppo", {}).get("layouts", {})
    listed, curves = 0, []
    for layout in reference.OLD_NAMES:
        sidecar_path = pretrained / f"rlhg-Overcooked-{layout}-v0.json"
        if not sidecar_path.is_file():
            continue
        sidecar = json.loads(sidecar_path.read_text())
        if "trained_by" not in sidecar:
            continue
        listed += 1
        check = sidecar.get("plateau") if sidecar.get("plateau", {}).get("plateaued") else sidecar.get("plateau_over_seeds")
        verdict = _plateau(check) + ("" if check is sidecar.get("plateau") else " (seeds' mean)")
        entry = extended.get(layout, {}).get("seed0")
        if entry is not None:
            seats = f"{entry['seat0']['mean']:.1f} / {entry['seat1']['mean']:.1f}"
            both = f"{entry['mean_of_seats']['mean']:.1f} {_fmt_ci(entry['mean_of_seats']['ci'])}"
            ratio = _ratio(entry["mean_of_seats"])
        else:
            row = cells.get(layout, {}).get("ppo_bc+h_proxy", {})
            if not row:
                continue
            s0, s1 = row["seat0"]["per_seed"]["seed0"], row["seat1"]["per_seed"]["seed0"]
            seats, both = f"{s0:.1f} / {s1:.1f}", f"{(s0 + s1) / 2:.1f}"
            ratio = f"{(s0 + s1) / 2 / reference.reference_cell(layout, 'ppo_bc+h_proxy')[0]:.2f}"
        lines.append(f"| {layout} | {sidecar['steps']:,} | {verdict} | {seats} | {both} | {ratio} |")
        image = pi0_curve_image(layout).relative_to("docs")  # the page sits in docs/
        curves.append(f"![{layout} pi_0 curve]({image.as_posix()})")
    return (
        [*lines, "", "Their whole training curves (return with the BC partner), continuations included:", "", *curves, ""]
        if listed
        else []
    )


def cost_table(results: dict[str, Any]) -> list[str]:
    trained = results.get("ppo", {}).get("training", {})
    if not trained:
        return []
    lines = [
        "## Cost",
        "",
        "Wall time on this machine's 2 cores (AMD EPYC, one torch thread per run, two runs at a time, so each had "
        "about one core; the load averages at each run's end are in the JSON). `train` includes the periodic "
        "evaluations of the plateau curve; `evaluate` is the 200 games with H_proxy. Plateaued: the check of "
        "`scripts/pretrain_pi0.py` (the last quarter of the evaluations less than 3 % above the quarter before), on "
        "each seed's curve and on the mean curve of the seeds; one seed's 16 episodes per evaluation leave its quarter "
        "means several percent of noise.",
        "",
        "| method | layout | seeds | steps per seed | train s per seed (mean) | evaluate s per seed | plateaued | "
        "last quarter against the one before | the seeds' mean curve |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    over_seeds = results.get("ppo", {}).get("plateau_over_seeds", {})
    for method, by_layout in trained.items():
        for layout in reference.OLD_NAMES:
            seeds = by_layout.get(layout)
            if not seeds:
                continue
            values = list(seeds.values())
            train = sum(v["train_seconds"] for v in values) / len(values)
            evaluate = sum(v["eval_seconds"] for v in values) / len(values)
            plateaued = sum(bool(v["plateaued"]) for v in values)
            gains = ", ".join("n/a" if v["relative_gain"] is None else f"{v['relative_gain']:+.1%}" for v in values)
            lines.append(
                f"| {method} | {layout} | {len(values)} | {values[0]['steps']:,} | {train:.0f} | {evaluate:.0f} "
                f"| {plateaued} of {len(values)} | {gains} | {_plateau(over_seeds.get(method, {}).get(layout))} |"
            )
    return [*lines, "", f"![training curves]({CURVES_IMAGE})", ""]


def plot_curves(results: dict[str, Any], path: Path) -> None:
    """Each PPO run's evaluation curve, one panel per method and layout."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    trained = results.get("ppo", {}).get("training", {})
    if not trained:
        return
    layouts = list(reference.OLD_NAMES)
    fig, axes = plt.subplots(len(trained), len(layouts), figsize=(3.2 * len(layouts), 2.6 * len(trained)), squeeze=False)
    for row, (method, by_layout) in enumerate(trained.items()):
        for col, layout in enumerate(layouts):
            axis = axes[row][col]
            for seed, run in sorted(by_layout.get(layout, {}).items()):
                axis.plot(run["curve"]["timesteps"], run["curve"]["task_mean"], label=seed)
            axis.set_title(f"{method} {layout}", fontsize=9)
            axis.tick_params(labelsize=7)
            if col == 0:
                label = "self-play soups" if method == "ppo_sp" else "return with partner"
                axis.set_ylabel(label, fontsize=8)
    for axis in axes.flat:
        if axis.get_lines():
            axis.legend(fontsize=7)
            break
    fig.supxlabel("training steps", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def render(results: dict[str, Any], pretrained: Path | None = None) -> str:
    """The page; ``pretrained``: the folder of the committed pi_0s (default: the checkout's)."""
    if pretrained is None:
        from sb3_rlhg.study.runs import PRETRAINED_DIR as pretrained
    lines = [HEADER, "## BC+H_proxy", ""]
    variants = [v for v in results.get("variants", {}) if not v.startswith("seed")]
    for variant in sorted(variants, key=lambda v: (v != "as_2019", v)):
        lines += bc_table(results, variant)
    lines += seed_table(results)
    lines += human_table(results)
    lines += ppo_tables(results)
    lines += variant_table(results)
    lines += pi0_table(results, pretrained)
    lines += cost_table(results)
    lines += [NOTES.strip(), ""]
    if results.get("ppo"):
        lines += [PPO_NOTES.strip(), ""]
    return "\n".join(lines)


def write_page(results: dict[str, Any], path: Path, pretrained: Path | None = None) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    plot_curves(results, path.parent / CURVES_IMAGE)
    path.write_text(render(results, pretrained))


NOTES = """
## The differences from 2019, and what each one measured

Read in human_aware_rl (master: `imitation/behavioural_cloning.py`, `experiments/bc_experiments.py`,
`human/process_dataframes.py`, the `data/` pickles and notebooks) and its overcooked_ai submodule (commit 6eaceb0).
Every figure below is a 100-games-per-seat measurement in the tables above (mean of the two seats, reward per
episode); "ours" is the committed clones (this project's recipe, seed 0).

1. **Unblocking when stuck** (2019: every BC agent; this project before: none). 2019's `ImitationAgentFromPolicy`
   keeps the (state, action) of its last `stuck_time + 1 = 4` decisions; once that history is full, if the
   player's position and orientation at the last 3 decisions and now are equal, the 3 actions taken there get
   probability 0 and the rest is renormalised before sampling. `ClonePartner(stuck_time=3)` does exactly this
   (pose read from the observation), on by default for the committed clones (`partner_stuck_time` of
   `OvercookedGame`, 0 turns it off). Measured (`no_unstuck` -> `as_2019`): cramped_room 54.4 -> 90.5,
   asymmetric_advantages 85.7 -> 131.3, coordination_ring 30.5 -> 56.2, random0 11.5 -> 22.9, random3 15.8 -> 35.3;
   the ratio to 2019 from 0.39-0.63 to 0.85-0.96. This is the difference that mattered most: without it two clones
   facing each other in a corridor stand there for the rest of the episode.
2. **The training recipe.** 2019 (`run_all_bc_experiments`, stable-baselines' `pretrain`): learning rate 1e-3,
   Adam epsilon 1e-8, minibatches of 64, a fixed 100 / 120 / 120 / 90 / 110 epochs (the five layouts in this
   page's order), the *final* weights kept, 15 % of the steps held out at random. Their `bc_metadata.pickle`
   files show the validation loss at its lowest in the first quarter of training and rising after (cramped_room
   BC seed 0: 0.728 -> 0.760): the 2019 clones are over-trained. Ours: learning rate 3e-3, epsilon 1e-5,
   minibatches of 256, early stopping on the validation loss (patience 15) keeping the best epoch, 20 % of the
   seat-episodes held out. `scripts/clone_overcooked_humans.py --recipe 2019` trains 2019's way (seed 0);
   its clones, unblocking (`recipe_2019`): 108.9 (1.02), 149.1 (1.09), 86.7 (1.34), 31.1 (1.21), 44.7 (1.09). The
   recipe matters, in both directions: it closes cramped_room's gap and overshoots coordination_ring and
   random0. Their held-out agreement (each on its own held-out episodes) is lower than ours on all ten clones (e.g.
   random0 BC 0.604 vs 0.653):
   over-training sharpens the distributions, so the clones hesitate less and cook more. With it 3 of 5 layouts
   are within 15 %, against 4 of 5 for ours, so the committed clones were **not** retrained.
3. **Which model of several seeds.** 2019 trained 5 seeds per clone and picked one BC and one H_proxy per layout
   by hand, "to more or less match in performance" and "non-best" ones (the comments in `bc_experiments.py`);
   their seeds' BC self-play spread (`bc_models_all_evaluations.pickle`): cramped_room 77.8-112.0,
   coordination_ring 67.4-87.2, random0 16.2-34.4. The seeds chosen in the code (`selected_models`) are not the
   ones `best_bc_model_paths.pickle` names (e.g. cramped_room train seed 0 vs 3), and the models are not
   published, so 2019's cell cannot be replayed. Ours, over training seeds (the table above; each seed its own
   BC and H_proxy): cramped_room 76.7-94.7, asymmetric_advantages 98.6-131.3, coordination_ring 42.2-69.8,
   random0 16.8-25.0, random3 33.5-38.8. The committed seed 0 is the best of four on asymmetric_advantages by
   21 reward; over seeds our recipe is 0.80-0.87 of 2019 on every layout (2 of 5 within 15 %), and 2019's recipe
   (item 2, seed 0 only) 1.02-1.34. The seed is as large a difference as any switch in this list, and 2019 chose
   theirs by looking at the results.
4. **2019's BC+H_proxy cell is one pair of models**: 100 games per seat with a standard error of 3-8 reward (not 5
   seeds); the ratio's CI carries that error. On random0 its two seats differ by 10.5 reward (20.5 / 31.0),
   more than our seat0/seat1 difference.
5. **The features** (partly switchable). 2019's `featurize_state` (overcooked_ai 6eaceb0) is 64 numbers (30 per player): the
   closest onion, dish and soup *including those on counters*, the closest empty / one-onion / two-onion /
   cooking / ready pot, a facing-an-empty-counter bit, walls, the other player's offset and an absolute position (player 1's is
   player 0's position: `abs_pos_p1 = np.array(p0.position)` in that code).
   Ours is overcooked-ai 1.1.0's 96 numbers, with objects on counters not seen (`counter_goals=False`). The 2019
   set is not reimplemented here; the part that can be switched, seeing objects on counters (clones trained with
   `--counter-goals`, our recipe, unblocking; `counters`), made things worse where measured: cramped_room 63.3
   (0.59, against 0.85) and random0 18.4 (0.72, against 0.89).
6. **random3's start cells.** The env starts random3 where the human trials start (player 0 at (6, 3), player 1 at
   (1, 3)); 2019's `random3.layout` starts them at (3, 3) and (3, 1) (the other four layouts start alike).
   From 2019's cells (`start_2019`, the committed clones): 32.4 (0.79) against 35.3 (0.86): no gain.
7. **The same in both** (checked, nothing to measure): the dynamics (a pot starts cooking when its third onion
   goes in, 20 steps, 20 a soup: 2019's `step_environment_effects` and this env, which replays all 76 trials
   exactly); the data (the training set sizes in 2019's `bc_metadata.pickle`, in batches of 64, match our clones'
   step counts to within one batch on all ten clones: the same trials, both seats, whole rounds); the network
   (64-64 tanh MLP, the categorical head); the play (sampled, both seats, 100 games of 400 steps each, from the
   layout's start state).

**cramped_room**, the one layout outside 15 % with the committed clones (0.85, CI [0.80, 0.90]): seed 1 of the
same recipe gives 94.7 (0.89, within), seed 2 76.7 (0.72); 2019's recipe gives 108.9 (1.02) but overshoots two
other layouts by more. No switch found here closes every layout at once: over seeds, our recipe sits about 15 %
below 2019's hand-picked pairs and 2019's recipe above them.

**human+human.** With 2019's filter (a round's first 400 game loops, rounds reaching a third of
`min_hh_rew_per_scenario`), the package's trials give 2019's figure exactly on four layouts. On cramped_room
they give 97.3 (15 rounds) against 97.5: 2019 filtered all rounds, the package ships only those that passed the
filter on the whole round, and one more round of 100 (five soups) gives exactly 97.5. Without the filter (every
round of the package) the figures are 3-16 % lower.

**Before this page**, the clones' `report.json` (10 episodes, BC as player 0, no unblocking) gave ratios 0.41 /
0.67 / 0.55 / 0.15 / 0.49; the same clones over 100 games per seat without unblocking give 0.51 / 0.63 / 0.47 /
0.45 / 0.39 (`no_unstuck`): ten games of one seat were too few, on random0 most of all.
"""

PPO_NOTES = """
## How the PPO agents were trained, against 2019

Read in human_aware_rl (master: `ppo/ppo.py`'s defaults, `experiments/ppo_{bc,sp,hm}_experiments.sh` and `.py`).

1. **Seats: as 2019.** One agent plays both seats: each episode the seats swap cooks with probability 1/2
   (`random_seats`, as overcooked-ai's gym env drew `agent_idx`). PPO_SP's two seats are both the learner (our
   SuperSuit path, `wrappers.vec.make_vec_env`: each game step gives a sample per seat, so its 3M samples are 1.5M
   game steps; 2019 trained on one seat's samples).
2. **Observations: not as 2019.** 2019's PPO saw the lossless 26-layer masks through 3 convolutions of 25 filters
   and 3 hidden layers of 64 (`NETWORK_TYPE="conv_and_mlp"`). Ours see the 96 features through SB3's 64-64 MLP,
   the clones' observation, so that PPO_BC can start from the BC clone; those features do not see objects on
   counters (`counter_goals=False`). On random0 (forced_coordination) every onion and dish goes to the other cook
   over a counter.
3. **Start: from the BC clone** (PPO_BC and PPO_Hp; 2019 trained from scratch). PPO_SP starts from scratch.
4. **Steps: far fewer.** Ours: PPO_BC and PPO_Hp 600k samples per run (seed 0 of PPO_BC continued on some
   layouts: the pi_0 table), PPO_SP 3M samples (at 600k its self-play curve still climbed on every layout). 2019's
   PPO_BC: 8e6 (cramped_room), 1e7 (asymmetric_advantages), 1.6e7 (coordination_ring), 9e6 (random0), 1.2e7
   (random3); PPO_SP: 6e6, 7e6, 1e7, 7.5e6, 8e6. The training curves above show where each run stood.
5. **Hyperparameters.** 2019: learning rate 1e-3 (1.5e-3 on random0 and random3, 6e-4 to 8e-4 for some PPO_SP),
   annealed; 12,000 samples per update, 8 epochs of 6-15 minibatches; entropy 0.1; clip 0.05; gradient norm 0.1;
   lambda 0.98; the shaped reward annealed to 0 over 1e6-6e6 steps; and PPO_BC's partner annealed from the agent
   itself to BC over `SELF_PLAY_HORIZON` (e.g. 5e5-3e6 steps on cramped_room; none on random0). Ours
   (`zoo_configs/overcooked/ppo.yml`): learning rate 3e-4, constant; 3,200 samples per update (8 envs of 400 steps),
   4 epochs of 800; entropy 0.01; clip 0.2; gradient norm 0.5; lambda 0.95; the shaped reward kept at weight 1; BC
   throughout.
6. **Which checkpoint.** 2019 scored the best checkpoint of each run, by its training partner's reward during
   training (`best=True` in `run_all_ppo_bc_experiments`); ours is the final one.
7. **The same:** the scoring (100 games per seat with H_proxy, both sampling, H_proxy unblocking when stuck, 400
   steps), the dynamics, the clones' training data.

## Where a PPO cell misses, measured (2026-12-22, seed 0 unless said)

- **PPO_BC on random0** (0.61 at 600k steps over 3 seeds): its curves still rose at 600k (last quarter +4.6 %,
  +19.9 %, +31.6 % on the quarter before, seeds 0-2). Seed 0 continued (`--extend`, the pi_0 table): with H_proxy
  57.2 at 1.2M steps, 71.2 (1.05x of 2019's 67.9) at 2.4M, 79.4 (1.17x) at 4.8M, where it plateaued (+1.5 %).
  The miss is the steps: 2019 trained 9e6. On the other four layouts PPO_BC is 1.09-1.95x of 2019's, not
  investigated.
- **PPO_SP** (seed 0; at 3M seed 1 also on cramped_room, 43.4, and asymmetric_advantages, 67.8; seed 0 puts 2 of
  5 layouts within 20 % at 600k and at 3M samples; the 600k runs:
  `--methods ppo_sp --seeds 0 --steps 600000 --train-out runs/overcooked_benchmark_sp600k`): with H_proxy, 600k /
  3M samples, ratio to 2019 in brackets: cramped_room 89.8 (0.86) / 66.4 (0.64), asymmetric_advantages 69.5 (0.99) /
  59.8 (0.85), coordination_ring 31.0 (0.44) / 40.0 (0.57), random0 19.0 (0.62) / 29.2 (0.96), random3 1.4 (0.04) /
  1.0 (0.03). On cramped_room training longer raised self-play's soups (6.5 a game at 600k, 11.0 from 0.9M on)
  and lowered the score with H_proxy: self-play's conventions drift from the human's. On random3 self-play never
  found a soup in 3M samples (its self-play curve is 0 throughout). 2019's PPO_SP differs in what item 5 lists
  (entropy 0.1 against our 0.01, the shaped reward annealed to 0, larger updates) and in training on one seat's
  samples (item 1); none of these is measured here yet, so the SP cells are not explained beyond the steps.
"""
