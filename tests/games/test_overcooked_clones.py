"""The committed BC / H_proxy clones of the Overcooked human trials: partners by name, the ids' default, package data."""

import fnmatch

import gymnasium as gym
import pytest
import torch as th

import wrappers
from wrappers.overcooked import CLONE_NAMES, CLONES_DIR, LAYOUT_NAMES, OvercookedGame, clone_path, clone_report

ROOT = CLONES_DIR.parents[2]


def weights(partner: wrappers.PolicyPartner) -> dict[str, th.Tensor]:
    return partner.policy.state_dict()


def same_weights(a: wrappers.PolicyPartner, b: wrappers.PolicyPartner) -> bool:
    wa, wb = weights(a), weights(b)
    return wa.keys() == wb.keys() and all(th.equal(wa[k], wb[k]) for k in wa)


def committed(layout: str, name: str) -> wrappers.PolicyPartner:
    return wrappers.PolicyPartner.load(str(clone_path(layout, name)))


def test_the_id_with_no_arguments_plays_with_the_bc_clone():
    env = gym.make("rlhg/Overcooked-cramped_room-v0")
    partner = env.unwrapped.embedded.partner
    assert isinstance(partner, wrappers.PolicyPartner) and partner.deterministic is False  # cloned humans sample
    assert same_weights(partner, committed("cramped_room", "bc"))
    assert not same_weights(partner, committed("cramped_room", "h_proxy"))
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and info["human_present"]
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert info["human_reward"].shape == (2,) and not (terminated or truncated)
    env.close()


def test_h_proxy_by_name_is_the_layouts_h_proxy_clone():
    env = gym.make("rlhg/Overcooked-coordination_ring-v0", partner="h_proxy", max_cycles=10)
    partner = env.unwrapped.embedded.partner
    assert partner.deterministic is False
    assert same_weights(partner, committed("coordination_ring", "h_proxy"))
    assert not same_weights(partner, committed("cramped_room", "h_proxy"))  # each layout has its own clones
    env.close()


@pytest.mark.parametrize("layout", LAYOUT_NAMES)
def test_every_layouts_clones_load_act_and_are_reported(layout):
    report = clone_report(layout)
    assert report["layout"] == layout
    assert report["settings"] == {"observation": "featurized", "counter_goals": False, "horizon": 400}
    assert set(report) == {"layout", "settings", "clones", "humans_train", "humans_test", "bc+bc", "bc+h_proxy"}
    assert set(report["clones"]) == set(CLONE_NAMES)
    for name, other in (("bc", "test"), ("h_proxy", "train")):
        entry = report["clones"][name]
        # relative to the report's folder: the committed report holds no machine's paths
        assert entry["path"] == f"{name}.zip" and (clone_path(layout).parent / entry["path"]).is_file()
        assert entry["trained_on"] == ("train" if name == "bc" else "test")
        assert 0.3 < entry["val_accuracy"] <= 1.0 and 0.3 < entry[f"{other}_accuracy"] <= 1.0
    for pair in ("bc+bc", "bc+h_proxy"):
        assert report[pair]["episodes"] == 10 and report[pair]["soups_mean"] >= 0.0
    assert report["humans_test"]["replayed_exactly"] == report["humans_test"]["n_trials"] > 0
    for name in CLONE_NAMES:
        # each clone in the human's seat, and in the other one (the observations are player-centric)
        for seat in ("player_0", "player_1"):
            env = wrappers.embed_partner("overcooked", name, human_seat=seat, layout=layout, max_cycles=100)
            events = []
            env.add_seat_observer(events.append)
            env.reset(seed=0)
            while env.agents:
                env.step(dict.fromkeys(env.agents, 4))  # the AI stays
            actions = [event["action"] for event in events if event["kind"] == "step"]
            assert len(actions) == 100 and set(actions) <= set(range(6))
            # sampled: mostly "stay" at the start, as the humans (p ~ 0.9), but not only
            assert len(set(actions)) > 2
            env.close()


def test_bad_partner_names_and_settings_are_refused():
    allowed = r"\['bc', 'h_proxy', 'h_proxy_noisy', 'expert', 'random'\]"
    with pytest.raises(ValueError, match=rf"no scripted 'novice' partner: expected one of {allowed}"):
        gym.make("rlhg/Overcooked-cramped_room-v0", partner="novice")
    with pytest.raises(ValueError, match=r"no scripted 'BC' partner"):
        gym.make("rlhg/Overcooked-cramped_room-v0", partner="BC")
    with pytest.raises(ValueError, match=r"Unknown Overcooked clone 'expert'"):
        clone_path("cramped_room", "expert")
    # the clones see the featurized observation without counter goals: another observation would be new to them
    with pytest.raises(ValueError, match=r"trained with other game settings.*counter_goals"):
        OvercookedGame(layout="random0", counter_goals=True, max_cycles=10).scripted_partner("bc", "player_0")
    assert isinstance(OvercookedGame(max_cycles=10).scripted_partner("random", "player_1"), wrappers.RandomPartner)


def test_the_clones_are_package_data_and_not_git_ignored():
    files = sorted(p.relative_to(CLONES_DIR.parent).as_posix() for p in CLONES_DIR.rglob("*") if p.is_file())
    assert len(files) == 3 * len(LAYOUT_NAMES)
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert all(any(fnmatch.fnmatch(f, pattern) for pattern in patterns["wrappers.overcooked"]) for f in files)
    ignore = (ROOT / ".gitignore").read_text().splitlines()
    assert "*.zip" in ignore and "!wrappers/overcooked/models/*/*.zip" in ignore[ignore.index("*.zip") :]
    # the study and the zoo configs point at them, not at a folder the clone script must fill first
    configs = [(ROOT / "zoo_configs" / f).read_text() for f in ("ppo_pretrain.yml", "study/ppo.yml")]
    assert all("init_policy_from: wrappers/overcooked/models/cramped_room/bc.zip" in text for text in configs)
