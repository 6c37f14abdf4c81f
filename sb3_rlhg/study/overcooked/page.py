"""The benchmark's page (``docs/overcooked_benchmark.md``): 2019's cell, ours and the ratio with its 95 % CI, per cell.

The tables are written from ``results/overcooked_benchmark.json``; the explanation of the cells that differ is
:data:`NOTES` (measured figures, kept here beside the code that measured them).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sb3_rlhg.study.overcooked import page_notes as notes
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
    if not results.get("ppo", {}).get("layouts"):
        return []
    cells = results.get("layouts", {})  # the headline: the recipe's PPO cells, PPO_SP's from ``headline_ppo_sp``
    ppo_sp = results.get("headline_ppo_sp", "ppo_sp")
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
        lines += [f"### {name}", ""]
        if pairing == "ppo_sp+h_proxy" and ppo_sp != "ppo_sp":
            lines += [f"The agent: `{ppo_sp}` (its variant in the variants table below), not the recipe's.", ""]
        lines += [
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


def _flat_zero(check: dict[str, Any]) -> bool:
    """Both quarters of a plateau check at 0 (its gain is then infinite, not a rise)."""
    return check.get("relative_gain") == float("inf") and check.get("last_quarter_mean") == 0


def _gain(check: dict[str, Any]) -> str:
    """A plateau check's last quarter against the one before (a quarter of 0 has no ratio: said in words)."""
    gain = check.get("relative_gain")
    if gain is None:
        return "n/a"
    if gain == float("inf"):
        return "0 in both quarters" if _flat_zero(check) else "up from 0"
    return f"{gain:+.1%}"


def _plateau(check: dict[str, Any] | None) -> str:
    if not check:
        return "n/a"
    state = "plateaued" if check["plateaued"] else "never rose" if _flat_zero(check) else "still rising"
    return f"{_gain(check)} ({state})"


def variant_table(results: dict[str, Any]) -> list[str]:
    """The PPO variants (``--train-variant``), beside the recipe's cell of the same layout."""
    cells = results.get("ppo", {}).get("layouts", {})
    rows = [
        (layout, name, entry)
        for layout, row in cells.items()
        for name, entry in row.items()
        if name not in PPO_PAIRINGS and not name.endswith("+self")
    ]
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
        gains = ", ".join(_gain(run) for run in runs.values())
        both = entry["mean_of_seats"]
        lines.append(
            f"| {layout} | `{rest}` | {both['seeds']} | {steps} | {entry['seat0']['mean']:.1f} / {entry['seat1']['mean']:.1f} "
            f"| {both['mean']:.1f} {_fmt_ci(both['ci'])} | {_ratio(both)} | {_ratio(recipe) if recipe else 'n/a'} | {gains} |"
        )
    return [*lines, ""]


def self_play_table(results: dict[str, Any]) -> list[str]:
    """PPO_SP with itself (``+self``: the recipe's and each variant's), against 2019's SP+SP."""
    cells = results.get("ppo", {}).get("layouts", {})
    rows = [
        (layout, name, entry)
        for layout in reference.OLD_NAMES
        for name, entry in cells.get(layout, {}).items()
        if name.endswith("+self")
    ]
    if not rows:
        return []
    lines = [
        "### PPO_SP with itself (2019's SP+SP)",
        "",
        "The team's reward per game of the PPO_SP agent with itself, both sampling, 100 games per seed on fresh seeds: "
        "the task skill self-play learned, apart from how it fits H_proxy.",
        "",
        "| layout | agent | seeds | 2019 SP+SP | ours (95 % CI) | ratio (95 % CI) |",
        "|---|---|---|---|---|---|",
    ]
    for layout, name, entry in rows:
        lines.append(
            f"| {layout} | `{name.split('+')[0]}` | {entry['seeds']} | {reference.reference_cell(layout, 'sp+sp')[0]:.1f} "
            f"| {entry['mean']:.1f} {_fmt_ci(entry['ci'])} | {_ratio(entry)} |"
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
            gains = ", ".join(_gain(v) for v in values)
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
    lines += self_play_table(results)
    lines += variant_table(results)
    lines += pi0_table(results, pretrained)
    lines += cost_table(results)
    lines += [notes.NOTES.strip(), ""]
    if results.get("ppo"):
        lines += [notes.PPO_NOTES.strip(), ""]
    return "\n".join(lines)


def write_page(results: dict[str, Any], path: Path, pretrained: Path | None = None) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    plot_curves(results, path.parent / CURVES_IMAGE)
    path.write_text(render(results, pretrained))
