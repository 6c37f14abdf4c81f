"""The Overcooked benchmark's PPO jobs: a tiny PPO_BC and PPO_SP run trained, scored with H_proxy in both seats,
collected into the table's cells, resumed without retraining, and committed as a pi_0 a user loads."""

import dataclasses
import json
import pathlib

import numpy as np
import pytest

from sb3_rlhg.study.overcooked import cli, training
from sb3_rlhg.study.overcooked.self_play import SELF_PLAY_EVALUATION
from sb3_rlhg.study.overcooked.training import TrainJob

TINY = {"steps": 6400, "eval_freq": 800, "eval_episodes": 4, "games": 2}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("benchmark")
    jobs = [TrainJob("ppo_bc", "random0", 0, **TINY), TrainJob("ppo_sp", "random0", 0, **TINY)]
    for job in jobs:
        training.run_job(job, out)
    return out, jobs


def test_an_unknown_method_is_named_with_the_choices():
    with pytest.raises(
        ValueError, match=r"Unknown benchmark method 'ppo_xx': expected one of \['ppo_bc', 'ppo_hp', 'ppo_sp'\]"
    ):
        TrainJob("ppo_xx", "random0", 0)


def test_a_variant_has_its_own_folder_and_zoo_overrides(tmp_path):
    job = TrainJob("ppo_bc", "random0", 2, variant="scratch")
    assert job.folder(tmp_path) == tmp_path / "ppo_bc_scratch" / "random0" / "seed2"
    cmd = job.zoo_command(tmp_path)
    assert cmd[cmd.index("-params") + 1 :] == ["init_policy_from:None"]
    assert "-params" not in TrainJob("ppo_bc", "random0", 2).zoo_command(tmp_path)
    assert training.cell_name(job) == "ppo_bc_scratch+h_proxy" and training.base_pairing("ppo_bc_scratch+h_proxy") == (
        "ppo_bc+h_proxy"
    )
    names = r"\['scratch', 'settings_2019', 'settings_2019_best', 'settings_2019_conv', 'settings_2019_ppo'\]"
    unknown = rf"Unknown benchmark variant 'warm': expected '' or one of {names}"
    with pytest.raises(ValueError, match=unknown):
        TrainJob("ppo_bc", "random0", 0, variant="warm")
    with pytest.raises(ValueError, match=r"The benchmark variant 'scratch' is for \['ppo_bc', 'ppo_hp'\], not 'ppo_sp'"):
        TrainJob("ppo_sp", "random0", 0, variant="scratch")


def test_self_play_with_2019s_settings_anneals_the_shaping_to_zero_and_raises_the_entropy_bonus(tmp_path):
    from stable_baselines3 import PPO

    from sb3_rlhg.study.overcooked.self_play import shaping_weight

    assert [shaping_weight(t, 900, 1 / 3) for t in (0, 150, 300, 600)] == [1.0, 0.5, 0.0, 0.0]
    assert shaping_weight(600, 900, None) == 1.0
    job = TrainJob("ppo_sp", "random0", 0, variant="settings_2019", **{**TINY, "steps": 9600})
    training.train(job, tmp_path)
    folder = job.folder(tmp_path)
    assert folder == tmp_path / "ppo_sp_settings_2019" / "random0" / "seed0"
    lines = (folder / "train.log").read_text().splitlines()
    logged = [float(line.split("reward_shaping=")[1]) for line in lines if line.startswith("Rollout")]
    # three rollouts of 3,200 samples, random0 annealed over a third of the run: the envs' weight at each start
    assert logged == [1.0, 0.0, 0.0]
    assert PPO.load(folder / "model.zip").ent_coef == 0.1
    assert training.cell_name(job) == "ppo_sp_settings_2019+h_proxy"


def test_the_best_checkpoint_is_the_update_with_self_plays_highest_sparse_reward_over_its_last_100_games(
    tmp_path, monkeypatch
):
    from stable_baselines3 import PPO

    from sb3_rlhg.study.overcooked import self_play

    monkeypatch.setattr(self_play, "BEST_THRESHOLD", -1.0)  # a tiny run cooks nothing: every first value is a best
    saves, save = [], self_play.save_model_atomic

    def noted(model, path):  # the best checkpoint's saves (the final model is saved the same way)
        if path.name == self_play.BEST_MODEL:
            saves.append(model.num_timesteps)
        return save(model, path)

    monkeypatch.setattr(self_play, "save_model_atomic", noted)
    job = TrainJob("ppo_sp", "random0", 0, variant="settings_2019_best", **{**TINY, "steps": 9600})
    record = training.train(job, tmp_path)
    assert record["model"] == self_play.BEST_MODEL and record["best"]["timesteps"] == saves[-1]
    # checked after each update (3,200 samples), saved when it beat every value before (the first one always does)
    assert saves[0] == 3200 and saves == sorted(set(saves)) and set(saves) <= {3200, 6400, 9600}
    assert PPO.load(job.folder(tmp_path) / self_play.BEST_MODEL).num_timesteps == saves[-1]
    from wrappers.overcooked.partner import ClonePartner

    loaded, load = [], ClonePartner.load.__func__
    monkeypatch.setattr(
        ClonePartner, "load", classmethod(lambda cls, path, **kw: loaded.append(path) or load(cls, path, **kw))
    )
    assert not training.finished(job, tmp_path)
    training.run_job(job, tmp_path)  # the table's games are the best checkpoint's, and so are self-play's
    assert self_play.evaluate_self_play(job, tmp_path)["rewards"] is not None
    # and the final model plays the same games beside it, as a cell of its own
    agents = [pathlib.Path(path).name for path in loaded if pathlib.Path(path).parent == job.folder(tmp_path)]
    assert agents == [self_play.BEST_MODEL, "model.zip"]  # (H_proxy is loaded the same way)
    assert training.finished(job, tmp_path) and (job.folder(tmp_path) / training.FINAL_EVALUATION).is_file()
    cells = training.collect([job], tmp_path)[0]["random0"]
    assert {"ppo_sp_settings_2019_best+h_proxy", "ppo_sp_settings_2019_best_final+h_proxy"} <= set(cells)
    assert training.base_pairing("ppo_sp_settings_2019_best_final+h_proxy") == "ppo_sp+h_proxy"

    monkeypatch.undo()
    real = TrainJob("ppo_sp", "random0", 1, variant="settings_2019_best", **{**TINY, "steps": 3200})
    with pytest.raises(RuntimeError, match=r"no update of self-play passed 2019's threshold .*50\.0"):
        training.train(real, tmp_path)  # random play does not cook 2.5 soups a game
    settings = TrainJob("ppo_sp", "random0", 1, variant="settings_2019", **{**TINY, "steps": 3200})
    assert json.loads(json.dumps(training.train(settings, tmp_path)))["best"] is None
    assert PPO.load(settings.folder(tmp_path) / "model.zip").num_timesteps == 3200


@pytest.mark.parametrize("variant", ["settings_2019_best", "settings_2019_conv"])
def test_a_killed_self_play_run_resumes_from_its_last_resume_file_to_the_model_it_would_have_had(
    variant, tmp_path, monkeypatch
):
    import torch as th
    from stable_baselines3 import PPO

    from sb3_rlhg.study.overcooked import self_play

    monkeypatch.setattr(self_play, "BEST_THRESHOLD", -1.0)  # a tiny run cooks nothing: every first value is a best
    monkeypatch.setattr(self_play, "RESUME_FREQ", 3200)  # at the start of every rollout but the first
    # three rollouts, evaluated in the middle of each (the evaluations draw from torch's generator too)
    job = TrainJob("ppo_sp", "random0", 0, variant=variant, **{**TINY, "steps": 9600, "eval_freq": 1600})
    whole = training.train(job, tmp_path / "whole")
    assert "resumed" not in whole and not (job.folder(tmp_path / "whole") / self_play.RESUME).exists()

    written, write = [], self_play.write_resume

    def killed_after_the_second(path, model, state):
        write(path, model, state)
        written.append(model.num_timesteps)
        if len(written) == 2:
            raise KeyboardInterrupt("killed")

    monkeypatch.setattr(self_play, "write_resume", killed_after_the_second)
    with pytest.raises(KeyboardInterrupt):
        training.train(job, tmp_path / "killed")
    folder = job.folder(tmp_path / "killed")
    assert written == [3200, 6400] and not (folder / training.RUN_RECORD).exists()
    assert self_play.resume_samples(job, folder) == 6400
    assert not self_play.resumable(dataclasses.replace(job, steps=12800), folder)  # another run's half is not resumed
    monkeypatch.setattr(self_play, "write_resume", write)
    record = training.train(job, tmp_path / "killed")
    assert record["resumed"]["timesteps"] == 6400 and record["resumed"]["seconds"] > 0
    assert "Resumed num_timesteps=6400" in (folder / "train.log").read_text()
    assert not (folder / self_play.RESUME).exists()
    assert record["best"] == whole["best"] and record["curve"] == whole["curve"]
    for name in ("model.zip", self_play.BEST_MODEL):
        resumed, uninterrupted = (PPO.load(f / name).policy.state_dict() for f in (folder, job.folder(tmp_path / "whole")))
        assert all(th.equal(resumed[key], uninterrupted[key]) for key in uninterrupted), name


def test_2019s_ppo_hyperparameters_keep_its_game_steps_an_update_and_a_minibatch_on_every_layout():
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_rlhg.study.overcooked import reference
    from sb3_rlhg.study.overcooked.self_play import self_play_settings

    variant = training.VARIANTS["settings_2019_ppo"]
    # ppo_sp_experiments.sh: LR and VF_COEF of each layout (simple, unident_s, random1, random0, random3)
    sp_2019 = {"cramped_room": (1e-3, 1), "asymmetric_advantages": (1e-3, 0.5), "coordination_ring": (6e-4, 0.5)}
    sp_2019 |= {"random0": (8e-4, 0.5), "random3": (8e-4, 0.5)}
    assert set(variant["layout_params"]) == set(reference.OLD_NAMES) == set(sp_2019)
    for layout, (lr, vf_coef) in sp_2019.items():
        params, slots = self_play_settings(training.CONFIG, layout, variant)
        game_steps = slots // 2 * params["n_steps"]  # two slots (seats) a game
        assert game_steps == 12_000 and game_steps / (slots * params["n_steps"] // params["batch_size"]) == 2_000
        assert (params["learning_rate"], params["vf_coef"], params["n_epochs"]) == (lr, vf_coef, 8)
        assert (params["clip_range"], params["max_grad_norm"], params["gae_lambda"], params["ent_coef"]) == (
            0.05,
            0.1,
            0.98,
            0.1,
        )
        PPO("MlpPolicy", make_vec_env("CartPole-v1", n_envs=slots), **params)  # every name is one of PPO's
    recipe, slots = self_play_settings(training.CONFIG, "random0", training.VARIANTS["settings_2019"])
    assert slots == 8 and recipe["learning_rate"] == 3e-4 and recipe["ent_coef"] == 0.1 and recipe["n_epochs"] == 4


def test_2019s_network_reads_the_lossless_masks_and_plays_with_a_clone_that_reads_features(tmp_path, monkeypatch):
    from gymnasium import spaces
    from stable_baselines3 import PPO

    from sb3_rlhg.study.overcooked import self_play
    from sb3_rlhg.study.overcooked.network import Conv2019
    from sb3_rlhg.study.overcooked.pairings import play_games

    with pytest.raises(ValueError, match=r"at least 3x3 cells, got an observation of shape \(96,\).*'lossless'"):
        Conv2019(spaces.Box(-1.0, 1.0, shape=(96,)))
    monkeypatch.setattr(self_play, "BEST_THRESHOLD", -1.0)  # a tiny run cooks nothing
    job = TrainJob("ppo_sp", "random0", 0, variant="settings_2019_conv", **{**TINY, "steps": 3200})
    training.run_job(job, tmp_path)
    model = PPO.load(job.folder(tmp_path) / self_play.BEST_MODEL)
    extractor = model.policy.features_extractor
    assert isinstance(extractor, Conv2019) and model.observation_space.shape == (5, 5, 26)
    convolutions = [layer for layer in extractor.net if layer.__class__.__name__ == "Conv2d"]
    dense = [layer for layer in extractor.net if layer.__class__.__name__ == "Linear"]
    assert [c.kernel_size for c in convolutions] == [(5, 5), (3, 3), (3, 3)] and {c.out_channels for c in convolutions} == {25}
    assert [d.in_features for d in dense] == [25 * 3 * 3, 64, 64] and model.policy.action_net.in_features == 64
    played = json.loads((job.folder(tmp_path) / training.EVALUATION).read_text())
    assert len(played["seat0"]) == len(played["seat1"]) == 2
    assert len(json.loads((job.folder(tmp_path) / SELF_PLAY_EVALUATION).read_text())["rewards"]) == 2

    seen = []

    class Still:  # stays put, noting what it sees
        def reset(self, seed=None):
            pass

        def __call__(self, obs, info):
            seen.append(np.shape(obs))
            return 4

    play_games("random0", (Still(), Still()), 1, 0, horizon=2, observation=("featurized", "lossless"))
    assert seen == [(96,), (5, 5, 26)] * 2


def test_each_job_trains_records_its_curve_and_plays_both_seats(trained):
    out, jobs = trained
    for job in jobs:
        record = json.loads((job.folder(out) / training.RUN_RECORD).read_text())
        assert record["job"]["method"] == job.method and record["seconds"] >= 0
        assert record["curve"]["timesteps"][-1] == job.steps and len(record["curve"]["task_mean"]) == 8
        assert set(record["curve"]["plateau"]) >= {"plateaued", "relative_gain"}
        assert (job.folder(out) / record["model"]).is_file()
        played = json.loads((job.folder(out) / training.EVALUATION).read_text())
        assert len(played["seat0"]) == len(played["seat1"]) == 2
        assert all(reward % 20 == 0 for reward in played["seat0"] + played["seat1"])  # whole soups
    bc = json.loads((jobs[0].folder(out) / training.RUN_RECORD).read_text())
    assert "random_seats:True" in bc["command"] and "partner:'bc'" in bc["command"]


def test_a_finished_job_is_kept_and_a_killed_one_is_trained_again(trained, tmp_path):
    out, jobs = trained
    record = jobs[0].folder(out) / training.RUN_RECORD
    before = record.stat().st_mtime_ns
    training.run_job(jobs[0], out)
    assert record.stat().st_mtime_ns == before
    killed = TrainJob("ppo_sp", "random0", 1, **{**TINY, "steps": 1600, "eval_freq": 800})
    killed.folder(tmp_path).mkdir(parents=True)
    (killed.folder(tmp_path) / "leftover.txt").write_text("half a run")
    training.train(killed, tmp_path)
    assert not (killed.folder(tmp_path) / "leftover.txt").exists()
    assert (killed.folder(tmp_path) / training.RUN_RECORD).is_file()


def test_a_finished_run_of_another_recipe_is_refused_not_taken(trained):
    out, jobs = trained
    longer = dataclasses.replace(jobs[0], steps=jobs[0].steps * 2)
    with pytest.raises(ValueError, match="another job.*'steps': 6400.*--train-out"):
        training.train(longer, out)


def test_collect_fills_the_cells_of_the_table_and_the_costs(trained):
    out, jobs = trained
    cells, costs = training.collect(jobs, out)
    for pairing in ("ppo_bc+h_proxy", "ppo_sp+h_proxy"):
        entry = cells["random0"][pairing]
        for seat in ("seat0", "seat1", "mean_of_seats"):
            assert entry[seat]["seeds"] == 1 and entry[seat]["ci"][0] <= entry[seat]["mean"] <= entry[seat]["ci"][1]
            assert set(entry[seat]["ratio"]) == {"ratio", "ci"}
        played = json.loads((jobs[0 if pairing.startswith("ppo_bc") else 1].folder(out) / training.EVALUATION).read_text())
        assert entry["seat0"]["mean"] == pytest.approx(np.mean(played["seat0"]))
        assert entry["mean_of_seats"]["games"] == 4
    assert set(costs) == {"ppo_bc", "ppo_sp"} and costs["ppo_bc"]["random0"]["seed0"]["steps"] == 6400
    # PPO_SP also played itself (2019's SP+SP column); PPO_BC did not
    self_play = json.loads((jobs[1].folder(out) / SELF_PLAY_EVALUATION).read_text())["rewards"]
    assert len(self_play) == 2 and not (jobs[0].folder(out) / SELF_PLAY_EVALUATION).exists()
    entry = cells["random0"]["ppo_sp+self"]
    assert entry["seeds"] == 1 and entry["games"] == 2 and entry["mean"] == pytest.approx(np.mean(self_play))
    assert "ppo_bc+self" not in cells["random0"] and set(entry["ratio"]) == {"ratio", "ci"}


def test_the_cli_lists_resumable_commands_and_writes_the_cells_and_the_page(trained, tmp_path, capsys):
    out, _ = trained
    args = ["--layout", "random0", "--seeds", "0", "1", "--train-out", str(out), "--out", str(tmp_path / "r.json")]
    cli.main([*args, "--methods", "ppo_bc", "ppo_sp", "--list"])
    listed = [line.split("\t") for line in capsys.readouterr().out.splitlines() if line.startswith("training")]
    assert [state for _, state, _ in listed] == ["done", "to do", "done", "to do"]  # seed 1 was never trained
    assert json.loads(listed[1][2].split(" ")[3].strip("'"))["seed"] == 1
    page = tmp_path / "docs" / "page.md"
    results = cli.main([*args, "--methods", "ppo_bc", "ppo_sp", "--page-only", "--page", str(page)])
    cell = results["layouts"]["random0"]["ppo_bc+h_proxy"]["seat0"]
    assert cell["seeds"] == 1 and "rewards" not in cell
    assert json.loads((tmp_path / "r.json").read_text())["ppo"]["training"]["ppo_sp"]["random0"]["seed0"]["steps"] == 6400
    text = page.read_text()
    assert "### PPO_BC+H_proxy" in text and "### PPO_SP+H_proxy" in text and "| ppo_sp | random0 | 1 | 6,400 |" in text
    assert "### PPO_SP with itself (2019's SP+SP)" in text and "| random0 | `ppo_sp` | 1 | 151.9 |" in text
    assert (page.parent / "images" / "overcooked_ppo_curves.png").stat().st_size > 0


def test_the_table_shows_the_ppo_sp_agent_chosen_for_it_until_another_is_chosen(trained, tmp_path, capsys):
    out, _ = trained
    results_path, page = tmp_path / "r.json", tmp_path / "page.md"
    args = ["--layout", "random0", "--seeds", "0", "--methods", "ppo_sp", "--train-out", str(out), "--out", str(results_path)]
    args += ["--page-only", "--page", str(page)]
    recipe = cli.main(args)["layouts"]["random0"]["ppo_sp+h_proxy"]
    saved = json.loads(results_path.read_text())
    assert saved["headline_ppo_sp"] == "ppo_sp" and "The agent:" not in page.read_text()
    variant = json.loads(json.dumps(saved["ppo"]["layouts"]["random0"]["ppo_sp+h_proxy"]))  # a variant's cells
    variant["mean_of_seats"]["mean"] = recipe["mean_of_seats"]["mean"] + 60.0
    saved["ppo"]["layouts"]["random0"]["ppo_sp_settings_2019_conv+h_proxy"] = variant
    results_path.write_text(json.dumps(saved))

    shown = cli.main([*args, "--headline-ppo-sp", "ppo_sp_settings_2019_conv"])["layouts"]["random0"]
    assert shown["ppo_sp+h_proxy"]["mean_of_seats"]["mean"] == pytest.approx(recipe["mean_of_seats"]["mean"] + 60.0)
    assert "rewards" not in shown["ppo_sp+h_proxy"]["seat0"]
    text = page.read_text()
    assert "The agent: `ppo_sp_settings_2019_conv`" in text
    assert f"| {recipe['mean_of_seats']['mean'] + 60.0:.1f} [" in text.split("### PPO_SP+H_proxy")[1].split("###")[0]
    kept = cli.main(args)["layouts"]["random0"]["ppo_sp+h_proxy"]  # a later run without the flag keeps the choice
    assert kept["mean_of_seats"]["mean"] == shown["ppo_sp+h_proxy"]["mean_of_seats"]["mean"]
    with pytest.raises(SystemExit):
        cli.main([*args, "--headline-ppo-sp", "ppo_sp_conv"])
    error = capsys.readouterr().err
    assert "unknown PPO_SP agent 'ppo_sp_conv'" in error and "'ppo_sp_settings_2019_conv'" in error


def test_the_cli_lists_how_far_a_killed_self_play_run_got(tmp_path, capsys):
    from stable_baselines3 import PPO

    from sb3_rlhg.study.overcooked import self_play

    out = tmp_path / "runs"
    args = ["--layout", "random0", "--seeds", "0", "1", "--methods", "ppo_sp", "--train-out", str(out), "--list"]
    job = TrainJob("ppo_sp", "random0", 1, training.METHODS["ppo_sp"]["steps"], eval_freq=100_000, games=100)
    model = PPO("MlpPolicy", "CartPole-v1", n_steps=64)  # what the listing reads is the saved count
    model.num_timesteps = 1_234_000
    self_play.write_resume(job.folder(out) / self_play.RESUME, model, {"job": dataclasses.asdict(job)})
    cli.main([*args, "--out", str(tmp_path / "r.json")])
    listed = [line.split("\t") for line in capsys.readouterr().out.splitlines() if line.startswith("training")]
    assert [row[1:2] + row[3:] for row in listed] == [["to do"], ["to do", "resumes at 1,234,000 of 3,000,000 samples"]]


def test_a_committed_pi0_loads_with_from_pretrained_alone(trained, tmp_path, monkeypatch):
    from sb3_rlhg import RLHG
    from sb3_rlhg.study import runs

    out, _ = trained
    monkeypatch.setattr(runs, "PRETRAINED_DIR", tmp_path / "pretrained")
    monkeypatch.setattr(runs, "ROOT", tmp_path)
    monkeypatch.setattr(training, "ROOT", tmp_path)
    plateau = json.loads((TrainJob("ppo_bc", "random0", 0).folder(out) / training.RUN_RECORD).read_text())["curve"]["plateau"]
    if not plateau["plateaued"]:
        with pytest.raises(RuntimeError, match="random0's PPO_BC \\(seed 0\\) has not plateaued"):
            training.commit_pi0("random0", out)
    sidecar = training.commit_pi0("random0", out, force=True)
    zip_path = tmp_path / "pretrained" / "rlhg-Overcooked-random0-v0.zip"
    assert sidecar["env"] == "rlhg/Overcooked-random0-v0" and sidecar["env_kwargs"]["random_seats"] is True
    assert json.loads(zip_path.with_suffix(".json").read_text())["curve"]["timesteps"][-1] == 6400
    from stable_baselines3.common.env_util import make_vec_env

    import wrappers  # noqa: F401

    model = RLHG.from_pretrained(zip_path, make_vec_env(sidecar["env"], n_envs=1))
    assert model.observation_space.shape == (96,)


def test_an_extended_run_continues_the_curve_and_becomes_the_committed_pi0(trained, tmp_path, monkeypatch):
    from sb3_rlhg.study import runs

    out, jobs = trained
    job = jobs[0]
    record = training.extend(job, out, 3200)
    base = json.loads((job.folder(out) / training.RUN_RECORD).read_text())["curve"]
    assert record["curve"]["timesteps"][: len(base["timesteps"])] == base["timesteps"]
    assert record["curve"]["timesteps"][len(base["timesteps"]) :] == [6400 + 800 * k for k in (1, 2, 3, 4)]
    assert "-i" in record["command"] and record["command"][record["command"].index("--seed") + 1] == "1"
    assert training.extend(job, out, 3200) == record  # done: kept
    training.evaluate(job, out, training.extension_folder(job, out, 3200))
    assert training.longest(job, out) == training.extension_folder(job, out, 3200)
    found = training.extensions(jobs, out)
    assert found["ppo_bc"]["random0"]["seed0"]["steps"] == 9600 and set(found) == {"ppo_bc"}
    monkeypatch.setattr(runs, "PRETRAINED_DIR", tmp_path / "pretrained")
    monkeypatch.setattr(training, "ROOT", tmp_path)
    sidecar = training.commit_pi0("random0", out, force=True)
    assert sidecar["steps"] == 9600 and sidecar["plateau_over_seeds"] is None
    from sb3_rlhg.study.overcooked.page import pi0_table

    table = pi0_table({"ppo": {"extended": found}}, tmp_path / "pretrained")
    assert [line for line in table if line.startswith("| random0 |")][0].startswith("| random0 | 9,600 |")
    assert "![random0 pi_0 curve](results/images/pi0_Overcooked-random0-ppo_bc.png)" in table
    assert (tmp_path / "docs" / "results" / "images" / "pi0_Overcooked-random0-ppo_bc.png").stat().st_size > 0
    chained = training.extend(job, out, 6400)  # on from the 3,200-step extension, not from the run
    assert chained["curve"]["timesteps"][: len(record["curve"]["timesteps"])] == record["curve"]["timesteps"]
    assert chained["curve"]["timesteps"][-1] == 6400 + 6400 and len(chained["segments"]) == 2
    assert chained["base_seconds"] == record["seconds"] + record["base_seconds"]
    with pytest.raises(ValueError, match="only the zoo runs"):
        training.extend(jobs[1], out, 3200)


def test_the_page_says_a_curve_of_zeros_in_words_not_as_an_infinite_gain():
    from sb3_rlhg.study.overcooked import page
    from sb3_rlhg.study.pretrain import plateau

    flat_zero = plateau(np.arange(8), np.zeros(8))
    assert page._gain(flat_zero) == "0 in both quarters" and page._plateau(flat_zero) == "0 in both quarters (never rose)"
    assert page._gain(plateau(np.arange(8), np.array([0, 0, 0, 0, 0, 0, 1, 1.0]))) == "up from 0"
    assert page._gain(plateau(np.arange(8), np.array([0, 0, 0, 0, 1, 1, 1.1, 1.1]))) == "+10.0%"
    assert page._gain({"relative_gain": None}) == "n/a"
