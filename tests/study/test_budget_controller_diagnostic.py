"""scripts/diagnose_budget.py: the controller's alpha and pooled spread, read from finished budget runs' files."""

import csv
import json
import math

import numpy as np
import pytest
from stable_baselines3.common.save_util import save_to_zip_file

from sb3_rlhg.budget import TaskBudget
from sb3_rlhg.study.diagnostics import budget_controller
from sb3_rlhg.study.frontiers import plan

GAME = "Overcooked-cramped_room"


def _finished_budget_run(out, run, episodes):
    """A run folder as the study leaves it: run.json, the zoo's progress.csv and the model zip with the controller."""
    controller = TaskBudget(run.task_retention, alpha_max=5.0)
    controller.set_reference(20.0, episodes[0])
    rows = []
    for rollout in episodes[1:]:
        alpha = controller.update(rollout)
        rows.append({"human/alpha": alpha, "human/task_measurement_weight": controller.last_weight, "time/x": 1})
    model = run.folder(out) / "hre" / "model.zip"
    model.parent.mkdir(parents=True)
    with open(model.parent / "progress.csv", "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows([{"human/alpha": "", "human/task_measurement_weight": "", "time/x": 0}, *rows])
    save_to_zip_file(model, data={budget_controller.SAVED_BUDGET: controller.state_dict()})
    record = {"run": run.to_dict(), "seconds": 1, "model": "hre/model.zip"}
    (run.folder(out) / "run.json").write_text(json.dumps(record))
    return controller


def test_the_diagnostic_reads_alpha_and_the_pooled_spread(tmp_path, capsys):
    rng = np.random.default_rng(0)
    runs = [run for seed in (0, 1) for run in plan.budget_runs(GAME, seed, (0.95,), ("hre",))]
    # the reference's 20 episodes, then 30 rollouts of 4, retention spread 0.1 around 0.9 (below the bound)
    controllers = [
        _finished_budget_run(tmp_path, run, [20 * rng.normal(1.0, 0.1, 20)] + [20 * rng.normal(0.9, 0.1, 4)] * 30)
        for run in runs
    ]
    summary = budget_controller.summarize(tmp_path, [*runs, *plan.budget_runs(GAME, 2, (0.95,), ("hre",))])
    entry = summary["games"][GAME]["hre_retention0.95"]
    assert [seed["seed"] for seed in entry["seeds"]] == [0, 1], "the unfinished seed 2 is left out"
    first = entry["seeds"][0]
    assert first["rollouts"] == 30 and first["alpha_final"] == pytest.approx(controllers[0].alpha)
    assert first["retention_spread"] == pytest.approx(math.sqrt(controllers[0].noise_sum_squares / controllers[0].noise_dof))
    assert 0.07 < first["retention_spread"] < 0.13, "the episodes' spread, 0.1"
    assert 0 < first["measurement_weight_mean"] < 1
    assert [seed["verdict"] for seed in entry["seeds"]] == [controller.verdict() for controller in controllers]
    assert first["verdict"] != "unmeasured"
    assert first["retention_final"] == pytest.approx(controllers[0].smoothed_retention)
    assert 0.85 < first["retention_final"] < 0.95, "the last rollouts' retention, 0.9"
    assert first["retention_final_se"] == pytest.approx(math.sqrt(controllers[0].smoothed_variance))
    budget_controller.main(["--runs", str(tmp_path), "--games", GAME, "--methods", "hre", "--json", str(tmp_path / "c.json")])
    printed = capsys.readouterr().out
    verdicts = sorted(controller.verdict() for controller in controllers)
    column = "2 " + verdicts[0] if verdicts[0] == verdicts[1] else f"1 {verdicts[0]}, 1 {verdicts[1]}"
    assert f"| {GAME} | hre_retention0.95 | 2 |" in printed and f"| {column} |" in printed
    assert f"| {entry['retention_final_median']:.3f} |" in printed
    assert json.loads((tmp_path / "c.json").read_text())["games"][GAME]["hre_retention0.95"]["seeds"][1]["seed"] == 1
    with pytest.raises(SystemExit, match="no finished budget runs"):
        budget_controller.main(["--runs", str(tmp_path / "empty"), "--games", GAME])


def test_with_the_training_partner_each_budget_run_is_set_against_pi_0_with_it(tmp_path, monkeypatch):
    runs = [run for seed in (0, 1) for run in plan.budget_runs(GAME, seed, (0.95,), ("hre",))]
    for run in runs:
        _finished_budget_run(tmp_path, run, [[20.0, 21.0], [19.0, 18.0]])
    calls = []

    def played(zip_path, algo, game, partner, episodes, deterministic, eval_seed, path, partner_kwargs=None):
        calls.append((algo, partner, partner_kwargs, path.name, eval_seed, deterministic))
        task, human = (20.0, 4.0) if algo == "ppo" else (19.0, 5.0)  # pi_0, then the budget runs
        return {"task": [task] * episodes, "human": [human] * episodes}

    monkeypatch.setattr(budget_controller, "evaluate_zip", played)
    result = budget_controller.with_partner(tmp_path, runs, "bc", 3, reps=50)["games"][GAME]
    assert result["partner"] == "bc" and result["episodes"] == 3
    row = result["agents"]["hre_retention0.95"]
    assert row["seeds"] == 2 and row["task_retention"] == pytest.approx(0.95) and row["human_ratio"] == pytest.approx(1.25)
    assert len(calls) == 3 and all(call[1:5] == ("bc", {"partner": "bc"}, "eval_train_bc.json", 90_000) for call in calls)
    assert all(call[5] is False for call in calls), "Overcooked's agents sample, as the study evaluates them"
