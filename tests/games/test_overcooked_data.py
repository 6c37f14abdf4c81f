"""The 2019 human trials: replay step for step, demonstrations, cloned partners (BC / H_proxy), bad input."""

import dataclasses
import importlib.util
import json
import pickle
import zipfile

import numpy as np
import pandas as pd
import pytest
import torch as th

import wrappers
from sb3_rlhg.demos.cloning import behaviour_clone, save_clone
from sb3_rlhg.demos.overcooked_trials import (
    HumanDataError,
    human_data_path,
    load_trials,
    pool_seats,
    replay_trial,
    trials_to_demonstrations,
)
from sb3_rlhg.demos.recording import load_demonstrations
from wrappers.overcooked import LAYOUT_NAMES, play_pair
from wrappers.overcooked.env import DATA_GRIDS, HumanDataGridworld, OvercookedGridworld


def clone_script():
    """The module behind scripts/clone_overcooked_humans.py."""
    return importlib.import_module("sb3_rlhg.demos.overcooked")


@pytest.fixture(scope="module")
def trials():
    """All trials of both splits, by split and layout (read once: parsing takes a few seconds)."""
    out = {}
    for split in ("train", "test"):
        for trial in load_trials(split):
            out.setdefault((split, trial.layout), []).append(trial)
    return out


@pytest.fixture(scope="module")
def cramped_train(trials):
    return trials["train", "cramped_room"]


@pytest.fixture(scope="module")
def cramped_demos(cramped_train):
    return trials_to_demonstrations(cramped_train[:4])


def test_data_grids_are_the_trials_layouts():
    for split in ("train", "test"):
        df = pd.read_pickle(human_data_path(split))
        grids = df.groupby("layout_name")["layout"].unique()
        assert sorted(grids.index) == sorted(LAYOUT_NAMES)
        for layout, values in grids.items():
            assert list(values) == [str(list(DATA_GRIDS[layout]))], layout


@pytest.mark.trains
@pytest.mark.parametrize("layout", LAYOUT_NAMES)
def test_a_full_trial_replays_step_for_step(layout, trials):
    trial = trials["test", layout][0]
    result = replay_trial(trial, resync=False)
    assert trial.n_steps > 1000
    assert result.start_equal and result.first_mismatch is None
    assert result.n_equal == result.n_steps == trial.n_steps  # every state as recorded
    assert result.rewards_match and result.soups * 5 == trial.score > 0  # the data's score
    assert result.exact


def test_replay_fails_with_the_package_cooking_rule(cramped_train, monkeypatch):
    for name in ("soup_to_be_cooked_at_location", "resolve_interacts"):
        monkeypatch.setattr(HumanDataGridworld, name, getattr(OvercookedGridworld, name))
    trial = cramped_train[0]
    result = replay_trial(trial)
    assert not result.exact and result.first_mismatch is not None
    # it diverges by the time the first pot is full (the recorded pot then starts cooking by itself)
    first_full = next(
        t
        for t, state in enumerate(trial.next_states)
        if any(obj.get("state", [None, 0])[1] == 3 for obj in state["objects"].values())
    )
    assert result.first_mismatch <= first_full


def test_demonstrations_per_seat_in_the_recording_format(cramped_train, cramped_demos, tmp_path):
    trials = cramped_train[:4]
    assert sorted(cramped_demos) == ["player_0", "player_1"]
    soups = sum(t.score for t in trials) / 5
    delivered = 0.0
    for seat, demos in cramped_demos.items():
        demos.check()
        assert demos.n_episodes == 4 and demos.n_steps == sum(t.n_steps for t in trials)
        assert demos.observations.shape[1] == 96 and demos.human_rewards.shape[1] == 2
        assert demos.metadata["game"] == "overcooked" and demos.metadata["seat"] == seat
        assert demos.truncated.sum() == 4 and not demos.terminated.any() and demos.human_present.all()
        index = int(seat[-1])
        np.testing.assert_array_equal(demos.actions[: trials[0].n_steps], trials[0].actions[:, index])
        assert demos.rewards.sum() == soups  # the team's soups
        delivered += demos.human_rewards[:, 0].sum()
        # every soup takes three onions; soups delivered were cooked from onions potted by someone
        assert demos.human_rewards[:, 1].sum() > 0
        path = demos.save(tmp_path / f"{seat}.npz").metadata
        loaded = load_demonstrations(tmp_path / f"{seat}.npz", game="overcooked", seat=seat)
        np.testing.assert_array_equal(loaded.observations, demos.observations)
        assert path["sessions"][0]["n_episodes"] == 4
    assert delivered == soups  # each soup was delivered by exactly one of the two
    onions = sum(d.human_rewards[:, 1].sum() for d in cramped_demos.values())
    assert onions >= 3 * soups
    pooled = pool_seats(cramped_demos)
    assert pooled.n_episodes == 8 and pooled.metadata["seat"] == "any"


def test_lossless_demonstrations(cramped_train):
    demos = trials_to_demonstrations(cramped_train[:1], observation="lossless", seats=("player_1",))
    assert demos["player_1"].observations.shape == (cramped_train[0].n_steps, 5 * 4 * 26)


def test_tiny_clone_beats_the_majority_action_and_plays_the_seat(cramped_demos, tmp_path):
    th.set_num_threads(1)
    pooled = pool_seats(cramped_demos)
    result = behaviour_clone(pooled, n_epochs=8, class_weights=None, seed=0)
    majority = np.bincount(pooled.actions).max() / pooled.n_steps  # "stay"
    assert result.val_accuracy > majority + 0.05
    path = save_clone(tmp_path / "bc.zip", result)
    clone = wrappers.PolicyPartner.load(str(path), deterministic=False)
    import gymnasium as gym

    env = gym.make("rlhg/Overcooked-cramped_room-v0", partner=clone, max_cycles=50)
    env.reset(seed=0)
    for _ in range(50):
        _, _, _, truncated, info = env.step(4)
    assert truncated and info["human_reward"].shape == (2,)
    # two clones together: the clone is a partner like any other, in either seat
    played = play_pair("cramped_room", {"player_0": clone, "player_1": clone}, n_episodes=2, max_cycles=50)
    assert played["soups"].shape == (2,) and "player_1/onions_potted" in played


def test_clone_script_builds_bc_and_h_proxy(tmp_path):
    main = clone_script().main
    report = main(
        [
            "--layout",
            "random0",
            "--out-dir",
            str(tmp_path),
            "--epochs",
            "2",
            "--episodes",
            "1",
            "--horizon",
            "40",
            "--trials",
            "2",
            "--no-progress",
        ]
    )["random0"]
    assert (tmp_path / "random0" / "bc.zip").is_file() and (tmp_path / "random0" / "h_proxy.zip").is_file()
    saved = json.loads((tmp_path / "random0" / "report.json").read_text())
    assert saved["clones"]["bc"]["trained_on"] == "train" and saved["clones"]["h_proxy"]["trained_on"] == "test"
    assert 0.0 < saved["clones"]["bc"]["test_accuracy"] <= 1.0
    assert saved["humans_train"]["n_trials"] == 2 and saved["humans_test"]["n_trials"] == 2
    assert set(report) >= {"bc+bc", "bc+h_proxy"}
    # the members of a BC pool: BC again with other seeds, added beside the clones and to their report
    quick = ["--layout", "random0", "--out-dir", str(tmp_path), "--epochs", "2", "--trials", "2", "--no-progress"]
    main([*quick, "--add-bc-seeds", "1", "2"])
    added = json.loads((tmp_path / "random0" / "report.json").read_text())
    assert {k: v for k, v in added.items() if k != "clones"} == {k: v for k, v in saved.items() if k != "clones"}
    assert added["clones"]["bc"] == saved["clones"]["bc"] and added["clones"]["h_proxy"] == saved["clones"]["h_proxy"]
    for seed in (1, 2):
        entry = added["clones"][f"bc_seed{seed}"]
        assert entry["seed"] == seed and entry["trained_on"] == "train" and entry["path"] == f"bc_seed{seed}.zip"
        weights = zipfile.ZipFile(tmp_path / "random0" / entry["path"]).read("policy.pth")
        assert weights != zipfile.ZipFile(tmp_path / "random0" / "bc.zip").read("policy.pth")
    with pytest.raises(SystemExit, match=r"error: --add-bc-seeds adds to .*random3/report\.json, which does not exist"):
        main([*quick[:1], "random3", *quick[2:], "--add-bc-seeds", "1"])
    with pytest.raises(SystemExit, match=r"error: .*random0/report\.json was built with .*'featurized'.*, not .*'lossless'"):
        main([*quick, "--observation", "lossless", "--add-bc-seeds", "1"])


def test_bad_data_files_and_names(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"No Overcooked human data at .*nowhere\.pickle"):
        load_trials(path=tmp_path / "nowhere.pickle")
    garbage = tmp_path / "garbage.pickle"
    garbage.write_bytes(b"\x80\x04not a pickle at all")
    with pytest.raises(HumanDataError, match=r"garbage\.pickle: unreadable Overcooked human data"):
        load_trials(path=garbage)
    other = tmp_path / "other.pickle"
    pd.DataFrame({"layout_name": ["cramped_room"], "state": ["{}"]}).to_pickle(other)
    with pytest.raises(HumanDataError, match=r"columns \['workerid_num', 'cur_gameloop'"):
        load_trials(path=other)
    not_a_frame = tmp_path / "list.pickle"
    not_a_frame.write_bytes(pickle.dumps([1, 2, 3]))
    with pytest.raises(HumanDataError, match="holds a list, expected a pandas DataFrame"):
        load_trials(path=not_a_frame)
    with pytest.raises(ValueError, match=r"Unknown Overcooked layout 'kitchen'.*cramped_room"):
        load_trials("train", "kitchen")
    with pytest.raises(ValueError, match=r"Unknown split 'validation'.*'train', 'test'"):
        load_trials("validation")
    with pytest.raises(HumanDataError, match="No trials given"):
        trials_to_demonstrations([])


def test_demonstrations_refuse_mixed_layouts_and_broken_trials(trials):
    mixed = [trials["train", "cramped_room"][0], trials["train", "random0"][0]]
    with pytest.raises(HumanDataError, match=r"several layouts \['cramped_room', 'random0'\]"):
        trials_to_demonstrations(mixed)
    trial = trials["train", "cramped_room"][0]
    actions = trial.actions[:100].copy()
    actions[5:] = 4  # nobody moves any more: the recorded states no longer follow
    broken = dataclasses.replace(
        trial, states=trial.states[:100], next_states=trial.next_states[:100], actions=actions, rewards=trial.rewards[:100]
    )
    with pytest.raises(HumanDataError, match=r"Trial cramped_room/\d+ does not replay \(first differing step \d+"):
        trials_to_demonstrations([broken])


def test_clone_script_reports_bad_files(tmp_path):
    main = clone_script().main
    with pytest.raises(SystemExit, match=r"error: No Overcooked human data at .*missing\.pickle"):
        main(["--layout", "random3", "--out-dir", str(tmp_path), "--train-data", str(tmp_path / "missing.pickle")])
    with pytest.raises(SystemExit):
        main(["--layout", "kitchen", "--out-dir", str(tmp_path)])


@pytest.mark.slow  # ~90 s: deselected from the default suite, run by scripts/slow_checks.sh
def test_all_76_trials_replay_step_for_step():
    results = [replay_trial(trial) for split in ("train", "test") for trial in load_trials(split)]
    assert len(results) == 76
    assert all(result.exact for result in results)
    assert sum(result.n_steps for result in results) == 91_102
