"""The Overcooked benchmark against Carroll et al. 2019: the reference table, the pairings, the command line."""

import json

import numpy as np
import pytest

from sb3_rlhg.study.overcooked import cli, pairings, reference
from wrappers.overcooked import clone_path


def test_the_reference_table_is_2019s():
    # the cells as the paper's table prints them, computed from the pickles' per-seed figures
    assert reference.reference_cell("cramped_room", "bc+h_proxy", "seat0")[0] == 103.5
    assert reference.reference_cell("random0", "bc+h_proxy")[0] == pytest.approx((20.5 + 31.0) / 2)
    assert reference.reference_cell("cramped_room", "ppo_bc+h_proxy", "seat0")[0] == pytest.approx(156.4)
    assert reference.reference_cell("asymmetric_advantages", "ppo_hp+h_proxy", "seat1")[0] == pytest.approx(185.2)
    assert reference.reference_cell("random3", "ppo_sp+h_proxy", "seat0")[0] == pytest.approx(31.0)
    assert reference.reference_cell("coordination_ring", "sp+sp")[0] == pytest.approx(190.8)
    assert reference.reference_cell("random0", "human+human")[0] == 94.0
    with pytest.raises(ValueError, match=r"Unknown Overcooked layout 'kitchen'.*'cramped_room'"):
        reference.reference_cell("kitchen", "bc+h_proxy")
    with pytest.raises(ValueError, match=r"Unknown pairing 'bc\+bc'.*'human\+human'"):
        reference.reference_cell("random0", "bc+bc")


def test_human_human_with_2019s_filter_gives_2019s_figure():
    # the package's trials, first 400 steps, rounds below a third of 2019's minimum dropped: their hh_performance
    for layout in ("asymmetric_advantages", "coordination_ring", "random0", "random3"):
        rewards = pairings.human_human(layout, filter_2019=True)
        assert rewards.mean() == pytest.approx(reference.HUMAN_HUMAN[layout][0])
        assert len(rewards) < len(pairings.human_human(layout))  # the filter dropped some trials


def test_bad_clones_and_layouts_are_refused_naming_both():
    with pytest.raises(ValueError, match=r"Unknown Overcooked layout 'kitchen'.*'random3'"):
        pairings.load_clone("kitchen", "bc")
    other = clone_path("cramped_room", "h_proxy")
    with pytest.raises(ValueError, match=r"trained with layout='cramped_room', the game has layout='random3'"):
        pairings.load_clone("random3", "h_proxy", path=other)
    with pytest.raises(ValueError, match=r"observation='featurized', the game has observation='lossless'"):
        pairings.load_clone("cramped_room", "h_proxy", path=other, observation="lossless")
    with pytest.raises(SystemExit):
        cli.main(["--layout", "kitchen", "--list"])


def test_games_are_reproducible_and_the_statistics_bracket_the_mean():
    def play(seed):
        players = (pairings.load_clone("cramped_room", "bc"), pairings.load_clone("cramped_room", "h_proxy"))
        return pairings.play_games("cramped_room", players, n_games=3, seed=seed, horizon=150)

    first, again, other = play(0), play(0), play(5)
    assert np.array_equal(first, again) and first.shape == (3,) and np.all(first % 20 == 0)
    assert not np.array_equal(np.concatenate([first, play(1)]), np.concatenate([other, play(6)]))
    rewards = np.array([0.0, 20, 40, 60, 100, 120])
    lo, hi = pairings.bootstrap_ci(rewards)
    assert lo < rewards.mean() < hi
    ratio = pairings.ratio_ci(rewards, (50.0, 5.0))
    assert ratio["ratio"] == pytest.approx(rewards.mean() / 50) and ratio["ci"][0] < ratio["ratio"] < ratio["ci"][1]
    narrow = pairings.ratio_ci(rewards, (50.0, 0.0))["ci"]
    assert narrow[1] - narrow[0] < ratio["ci"][1] - ratio["ci"][0]  # 2019's uncertainty widens the ratio's CI


def test_self_play_games_played_at_once_take_the_same_actions_as_one_game_at_a_time(monkeypatch):
    from sb3_rlhg.study.runs import PRETRAINED_DIR
    from wrappers.overcooked.env import OvercookedParallelEnv
    from wrappers.partners.policy import PolicyPartner

    policy = PolicyPartner.load(str(PRETRAINED_DIR / "rlhg-Overcooked-cramped_room-v0.zip")).policy
    actions: dict[int, list] = {}  # each env's actions, envs in the order they first stepped
    step = OvercookedParallelEnv.step

    def logged(env, joint):
        actions.setdefault(id(env), []).append(dict(joint))
        return step(env, joint)

    monkeypatch.setattr(OvercookedParallelEnv, "step", logged)
    players = (PolicyPartner(policy, deterministic=False), PolicyPartner(policy, deterministic=False))
    one_by_one = pairings.play_games("cramped_room", players, n_games=3, seed=7, horizon=200)
    (sequential,), actions = list(actions.values()), {}
    at_once = pairings.play_self_play_games(policy, "cramped_room", 3, seed=7, horizon=200)
    assert [len(game) for game in actions.values()] == [200, 200, 200]
    assert sum(actions.values(), []) == sequential  # the same draws, game for game
    assert np.array_equal(at_once, one_by_one) and at_once.sum() > 0  # the committed pi_0 cooks with itself
    assert len({json.dumps(game) for game in actions.values()}) == 3  # each game its own seeds


def test_the_benchmark_writes_cells_resumes_and_writes_the_page(tmp_path, capsys):
    out, page = tmp_path / "bench.json", tmp_path / "bench.md"
    argv = ["--layout", "random0", "--variant", "as_2019", "--games", "2", "--out", str(out), "--page", str(page)]
    argv += ["--methods", "--train-out", str(tmp_path / "runs")]  # no PPO jobs: their own tests train tiny ones
    cli.main(argv)
    saved = json.loads(out.read_text())
    cell = saved["layouts"]["random0"]["bc+h_proxy"]["seat0"]
    assert set(cell) >= {"mean", "ci", "seeds", "games"} and cell["games"] == 2 and "rewards" not in cell
    assert saved["variants"]["as_2019"]["settings"]["stuck_time"] == 3
    assert saved["layouts"]["random0"]["human+human"]["mean"] == pytest.approx(94.0)
    assert "| random0 | 20.5 / 31.0 |" in page.read_text() and "not run" in page.read_text()
    cli.main(argv)  # a finished job is not played again
    assert "[as_2019 random0] done, kept" in capsys.readouterr().out
    cli.main([*argv, "--list"])
    assert "as_2019          random0                done" in capsys.readouterr().out
    merged = tmp_path / "merged.json"
    cli.main(["--out", str(merged), "--page", str(tmp_path / "merged.md"), "--merge", str(out), "--page-only"])
    assert json.loads(merged.read_text())["variants"] == saved["variants"]


def test_the_2019_recipe_trains_all_epochs_and_keeps_the_last(tmp_path):
    from sb3_rlhg.demos.overcooked import main

    args = ["--layout", "random0", "--epochs", "3", "--episodes", "1", "--horizon", "40", "--trials", "2", "--no-progress"]
    report = main([*args, "--recipe", "2019", "--out-dir", str(tmp_path / "2019")])["random0"]
    for name in ("bc", "h_proxy"):
        entry = report["clones"][name]
        assert entry["best_epoch"] == 3  # the final weights, whatever the validation loss did
        assert entry["training"] == {
            "recipe": "2019",
            "learning_rate": 1e-3,
            "batch_size": 64,
            "keep": "last",
            "val_fraction": 0.15,
            "adam_eps": 1e-8,
            "n_epochs": 3,
            "patience": 15,
        }
    assert report["bc+h_proxy"]["stuck_time"] == 3
    ours = main([*args, "--out-dir", str(tmp_path / "ours"), "--stuck-time", "0"])["random0"]
    assert ours["clones"]["bc"]["training"]["keep"] == "best" and ours["bc+bc"]["stuck_time"] == 0
    from sb3_rlhg.demos.cloning import behaviour_clone

    with pytest.raises(ValueError, match="keep='first'"):
        behaviour_clone(None, keep="first")


def test_2019s_random3_start_cells_can_be_played():
    from wrappers.overcooked.env import OvercookedParallelEnv

    env = OvercookedParallelEnv("random3", horizon=10)
    env.reset()
    assert [p.position for p in env.state_.players] == [(6, 3), (1, 3)]  # the trials' start
    env.reset(options={"state": pairings.start_state(env, pairings.START_2019["random3"])})
    assert [p.position for p in env.state_.players] == [(3, 3), (3, 1)]  # 2019's random3.layout
    assert cli.jobs(cli.VARIANTS, ["as_2019", "start_2019"], ["random0", "random3"]) == [
        ("as_2019", "random0"),
        ("as_2019", "random3"),
        ("start_2019", "random3"),
    ]


def test_the_mean_over_seeds_weighs_each_seed_alike_and_its_ci_holds_the_seed_spread():
    per_seed = [np.array([100.0, 120, 110, 90]), np.array([40.0, 60, 50, 50, 40, 60, 50, 50])]
    spread = pairings.seeds_ratio_ci(per_seed, (100.0, 0.0), reps=2000)
    assert spread["mean"] == pytest.approx(77.5) and spread["seeds"] == 2  # (105 + 50) / 2, not the mean of all games
    assert spread["ci"][0] < 60 and spread["ci"][1] > 95  # the two seeds' own means lie inside
    assert spread["ratio"]["ratio"] == pytest.approx(0.775)
    results = {"variants": {}}
    for name, rewards in zip(("as_2019", "seed1"), per_seed, strict=True):
        cells = {seat: {"rewards": list(rewards)} for seat in ("seat0", "seat1")}
        results["variants"][name] = {"layouts": {"random0": {"bc+h_proxy": cells}}}
    row = cli.seed_spread(results)["random0"]
    assert row["per_seed"] == {"as_2019": 105.0, "seed1": 50.0} and row["seeds"] == 2
