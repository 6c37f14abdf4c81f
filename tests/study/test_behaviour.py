"""The behaviour probes of the study count what they say, on episodes whose answer is known."""

import json
import sys

import gymnasium as gym
import numpy as np
import pytest

import wrappers  # noqa: F401  (registers the ids)
from sb3_rlhg.study.diagnostics.behaviour import OVERCOOKED_STAY, KAZProbe, OvercookedProbe, _merge
from sb3_rlhg.study.frontiers.page import format_behaviour
from wrappers.partners import KAZArcherPartner


def _play(env_id: str, probe, policy, steps: int, **kwargs) -> dict:
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=3)
    for _ in range(steps):
        action = policy(obs)
        probe.before(env, action)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        if done:
            obs, _ = env.reset()
        probe.after(env, float(reward), info, done)
    env.close()
    return probe.summary()


def test_an_ai_that_stays_put_leaves_every_onion_and_soup_to_the_human():
    stats = _play("rlhg/Overcooked-cramped_room-v0", OvercookedProbe(), lambda obs: OVERCOOKED_STAY, 800, partner="h_proxy")
    assert stats["ai_idle_share"] == 1.0
    assert stats["human_share_of_onions"] == 1.0  # H_proxy pots onions on cramped_room; the AI never moves
    assert 0.0 <= stats["adjacent_share"] < 1.0


def test_kaz_probe_counts_the_ais_kills_and_splits_them_by_side():
    idle = _play("rlhg/KAZ-v0", KAZProbe(), lambda obs: 5, 900, partner="novice")
    assert idle["ai_kills_per_episode"] == 0.0 and np.isnan(idle["ai_kills_on_human_side_share"])
    archer = KAZArcherPartner("expert")  # the scripted expert plays the AI's seat from its flattened observation
    archer.reset(0)
    probes = [KAZProbe(), KAZProbe()]
    shooting = [_play("rlhg/KAZ-v0", probe, lambda obs: archer(obs.reshape(-1, 5), {}), 900) for probe in probes]
    assert shooting[0]["ai_kills_per_episode"] > 5
    assert 0.0 <= shooting[0]["ai_kills_on_human_side_share"] <= 1.0
    # merging two env copies' probes: the kills add up
    merged = _merge(probes)
    assert merged["ai_kills_per_episode"] * 2 == probes[0].kills + probes[1].kills


def test_overcooked_probe_counts_soups_per_whole_episode_the_team_s_beside_the_human_s():
    env = gym.make("rlhg/Overcooked-cramped_room-v0", partner="h_proxy")
    probe, returns, current = OvercookedProbe(), [], 0.0
    env.reset(seed=3)
    for _ in range(1000):  # 2 whole episodes of 400 steps, and part of a third that must not count
        probe.before(env, OVERCOOKED_STAY)
        _, reward, terminated, truncated, info = env.step(OVERCOOKED_STAY)
        current += float(reward)
        done = terminated or truncated
        if done:
            env.reset()
            returns.append(current)
            current = 0.0
        probe.after(env, float(reward), info, done)
    env.close()
    stats = probe.summary()
    assert len(returns) == 2 and sum(returns) > 0  # H_proxy delivers soups alone on cramped_room
    assert stats["team_soups_per_episode"] == np.mean(returns)  # the task reward is the team's soups
    assert stats["human_soups_per_episode"] == stats["team_soups_per_episode"]  # an AI that stays put delivers none


def test_merge_keeps_the_agents_not_measured_again(tmp_path, monkeypatch):
    from sb3_rlhg.study.diagnostics import behaviour

    path = tmp_path / "behaviour.json"
    earlier = {"game": "Overcooked-cramped_room", "partner": "H_proxy", "steps_per_env": 40, "command": "earlier"}
    earlier["agents"] = {"pi_0": {"ai_idle_share": -1.0}, "hre_alpha1": {"ai_idle_share": 0.5, "seeds": 5}}
    path.write_text(json.dumps(earlier))
    argv = ["diagnose_behaviour.py", "--game", "Overcooked-cramped_room", "--runs", str(tmp_path / "none")]
    argv += ["--names", "hre_retention0.95", "--retentions", "0.95", "--steps", "40", "--json", str(path), "--merge"]
    monkeypatch.setattr(sys, "argv", argv)
    behaviour.main()
    merged = json.loads(path.read_text())
    assert list(merged["agents"]) == ["pi_0", "hre_alpha1"], "the earlier order; no budget run to measure"
    assert merged["agents"]["hre_alpha1"] == earlier["agents"]["hre_alpha1"]
    assert 0.0 <= merged["agents"]["pi_0"]["ai_idle_share"] <= 1.0, "pi_0 measured again"
    assert merged["command"][0] == "earlier" and "--merge" in merged["command"][1]
    assert "`earlier`, then `scripts/diagnose_behaviour.py" in format_behaviour(
        [{**merged, "agents": {"pi_0": merged["agents"]["pi_0"]}}]
    )
    monkeypatch.setattr(sys, "argv", [*argv[:-5], "--steps", "80", "--json", str(path), "--merge"])
    with pytest.raises(SystemExit, match="at 40 steps per env"):
        behaviour.main()
