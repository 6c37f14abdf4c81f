"""The committed BC / H_proxy clones of the Overcooked human trials: partners by name (one by one or as a pool), the ids'
default, package data."""

import fnmatch

import gymnasium as gym
import pytest
import torch as th

import wrappers
from wrappers.overcooked import (
    CLONE_NAMES,
    CLONE_POOLS,
    CLONES_DIR,
    LAYOUT_NAMES,
    OvercookedGame,
    clone_path,
    clone_report,
)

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
    for name in CLONE_NAMES:
        entry, other = report["clones"][name], "train" if name == "h_proxy" else "test"
        # relative to the report's folder: the committed report holds no machine's paths
        assert entry["path"] == f"{name}.zip" and (clone_path(layout).parent / entry["path"]).is_file()
        assert entry["trained_on"] == ("test" if name == "h_proxy" else "train")
        assert 0.3 < entry["val_accuracy"] <= 1.0 and 0.3 < entry[f"{other}_accuracy"] <= 1.0
    # the BC of other training seeds: the same trials, other weights
    seeds = [name for name in CLONE_NAMES if name.startswith("bc_seed")]
    assert [report["clones"][name]["seed"] for name in seeds] == [1, 2]
    assert not any(same_weights(committed(layout, "bc"), committed(layout, name)) for name in seeds)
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


def test_the_bc_pool_by_name_draws_one_of_its_clones_each_episode():
    """``partner="bc_pool"``: BC of training seeds 0, 1 and 2, each playing whole episodes, drawn at random."""
    assert CLONE_POOLS == {"bc_pool": ("bc", "bc_seed1", "bc_seed2")}
    env = gym.make("rlhg/Overcooked-random0-v0", partner="bc_pool", max_cycles=20)
    pool = env.unwrapped.embedded.partner
    assert isinstance(pool, wrappers.PartnerPool) and pool.names == ["bc", "bc_seed1", "bc_seed2"]
    for member, name in zip(pool.partners, pool.names, strict=True):
        assert same_weights(member, committed("random0", name)) and member.deterministic is False
        assert member.stuck_time == 3  # each unblocks as the named clones do
    drawn = []
    for episode in range(30):
        env.reset(seed=episode)
        drawn.append(pool.current_name)
        for _ in range(3):
            env.step(env.action_space.sample())
        assert pool.current_name == drawn[-1]  # the same clone for the whole episode
    assert set(drawn) == set(pool.names)
    again = []
    for episode in range(30):
        env.reset(seed=episode)
        again.append(pool.current_name)
    assert again == drawn  # seeded episodes draw the same clones
    env.close()


def test_bad_partner_names_and_settings_are_refused():
    allowed = r"\['bc', 'h_proxy', 'bc_seed1', 'bc_seed2', 'bc_pool', 'h_proxy_noisy', 'expert', 'random'\]"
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
    assert len(files) == (len(CLONE_NAMES) + 1) * len(LAYOUT_NAMES)  # the zips and report.json
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert all(any(fnmatch.fnmatch(f, pattern) for pattern in patterns["wrappers.overcooked"]) for f in files)
    ignore = (ROOT / ".gitignore").read_text().splitlines()
    assert "*.zip" in ignore and "!wrappers/overcooked/models/*/*.zip" in ignore[ignore.index("*.zip") :]
    # the study and the zoo configs point at them, not at a folder the clone script must fill first
    configs = [(ROOT / "zoo_configs" / f).read_text() for f in ("ppo_pretrain.yml", "study/ppo.yml")]
    assert all("init_policy_from: wrappers/overcooked/models/cramped_room/bc.zip" in text for text in configs)
