"""Episode-level behaviour: human-agent vs agent-only episodes (beta), the filler, reproducibility, bad input."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from helpers import SpacesEnv

from wrappers import PolicyPartner, embed_partner, make_game
from wrappers.partners.scripted import MPE_RIGHT


class CountingPartner:
    """Plays a fixed action and counts its calls and resets."""

    def __init__(self, action: Any = 0) -> None:
        self.action = action
        self.calls = 0
        self.resets: list[int | None] = []

    def reset(self, seed: int | None = None) -> None:
        self.resets.append(seed)

    def __call__(self, obs: Any, info: dict) -> Any:
        self.calls += 1
        return self.action


def test_agent_only_rate_is_one_minus_beta_and_filler_plays() -> None:
    beta, n = 0.7, 400
    partner, filler = CountingPartner(MPE_RIGHT), CountingPartner(1)
    env = embed_partner("spread", partner, beta=beta, filler=filler, max_cycles=3)
    agent_only = 0
    for ep in range(n):
        calls_before = (partner.calls, filler.calls)
        obs, infos = env.reset(seed=1000 + ep if ep == 0 else None)
        present = infos["agent_1"]["human_present"]
        assert obs["agent_1"][-1] == float(present)  # the gate (on by default for beta < 1)
        while env.agents:
            obs, _, _, _, infos = env.step({"agent_1": 0})
            assert infos["agent_1"]["human_present"] == present
            assert obs["agent_1"][-1] == float(present)
        played = (partner.calls - calls_before[0], filler.calls - calls_before[1])
        # exactly one of them played the human's seat, all 3 steps
        assert played == ((3, 0) if present else (0, 3))
        agent_only += not present
    # binomial(n, 1 - beta): mean 120, sd ~9.2; 4 sd bounds
    sd = np.sqrt(n * beta * (1 - beta))
    assert abs(agent_only - n * (1 - beta)) < 4 * sd, agent_only
    assert len(filler.resets) == agent_only and len(partner.resets) == n - agent_only


def test_filler_moves_the_human_seat() -> None:
    # the filler's actions really drive the seat: always-right moves agent_0 to larger x
    env = embed_partner("spread", CountingPartner(0), beta=0.0, filler=CountingPartner(MPE_RIGHT), max_cycles=10)
    env.reset(seed=0)
    world = env.game.env.unwrapped.world
    x0 = world.agents[0].state.p_pos[0]
    while env.agents:
        env.step({"agent_1": 0})
    assert world.agents[0].state.p_pos[0] > x0 + 0.5


@pytest.mark.parametrize("beta", [0.0, 1.0])
def test_beta_extremes(beta: float) -> None:
    env = embed_partner("tag", "expert", beta=beta, filler="random", max_cycles=2)
    for ep in range(20):
        _, infos = env.reset(seed=ep)
        assert infos["adversary_1"]["human_present"] is (beta == 1.0)


@pytest.mark.parametrize("game", ["kaz", "tag", "spread"])
def test_same_seed_same_episodes(game: str) -> None:
    def rollout(seed: int = 42) -> list:
        env = embed_partner(game, "novice", beta=0.5, filler="random", max_cycles=80)
        rng = np.random.default_rng(0)
        trace = []
        for ep in range(3):
            obs, infos = env.reset(seed=seed if ep == 0 else None)
            trace.append(("reset", {a: o.tobytes() for a, o in obs.items()}, infos[env.agents[0]]["human_present"]))
            while env.agents:
                obs, rew, term, trunc, infos = env.step({a: int(rng.integers(env.action_space(a).n)) for a in env.agents})
                trace.append(
                    (
                        {a: o.tobytes() for a, o in obs.items()},
                        rew,
                        term,
                        trunc,
                        {a: (i["human_reward"].tobytes(), i["human_present"]) for a, i in infos.items()},
                    )
                )
        return trace

    first, second = rollout(), rollout()
    assert first == second
    assert rollout(43) != first  # and a different seed gives a different game


def test_gym_make_seed_reproducible() -> None:
    def run(seed: int) -> list:
        env = gym.make("rlhg/Tag-v0", partner="novice", max_cycles=30)
        obs, _ = env.reset(seed=seed)
        out = [obs.tobytes()]
        for t in range(30):
            obs, r, term, trunc, info = env.step(t % 5)
            out.append((obs.tobytes(), r, float(info["human_reward"][0])))
        return out

    assert run(5) == run(5)
    assert run(5) != run(6)


# ---- bad input ---------------------------------------------------------------------------------


def test_unknown_seat() -> None:
    with pytest.raises(ValueError, match=r"Unknown human seat 'archer_7'.*archer_0"):
        embed_partner("kaz", "expert", human_seat="archer_7")
    # the prey is part of the env in Tag, not a seat a human can take
    with pytest.raises(ValueError, match=r"'agent_0'.*adversary_0"):
        embed_partner("tag", "expert", human_seat="agent_0")


@pytest.mark.parametrize("bad", [7, -1, 1.5, "left", np.array([1, 2])])
def test_partner_action_outside_space(bad: Any) -> None:
    env = embed_partner("tag", CountingPartner(bad), max_cycles=5)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"returned action .* for seat 'adversary_0': expected an element of Discrete\(5\)"):
        env.step({"adversary_1": 0})


def test_partner_numpy_integer_action_is_fine() -> None:
    env = embed_partner("tag", CountingPartner(np.int64(3)), max_cycles=5)
    env.reset(seed=0)
    env.step({"adversary_1": 0})


def test_filler_bad_action_names_filler() -> None:
    env = embed_partner("spread", "expert", beta=0.0, filler=CountingPartner(9), max_cycles=5)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="The filler"):
        env.step({"agent_1": 0})


@pytest.mark.parametrize("beta", [-0.1, 1.5, float("nan"), "0.5", None])
def test_beta_out_of_range(beta: Any) -> None:
    with pytest.raises(ValueError, match=r"beta=.*expected a probability in \[0, 1\]"):
        embed_partner("tag", "expert", beta=beta, filler="random")


def test_beta_below_one_needs_filler() -> None:
    with pytest.raises(ValueError, match=r"beta=0.9 < 1 needs a filler"):
        embed_partner("kaz", "expert", beta=0.9)
    with pytest.raises(ValueError, match="needs a filler"):
        gym.make("rlhg/Spread-v0", beta=0.5)


def test_unsupported_game() -> None:
    with pytest.raises(ValueError, match=r"Unsupported game 'pong'.*'kaz', 'overcooked', 'spread', 'tag'"):
        embed_partner("pong")
    with pytest.raises(ValueError, match="Unsupported game"):
        make_game("simple_adversary_v3")


def test_unknown_partner_level_and_non_partner() -> None:
    with pytest.raises(ValueError, match=r"Unknown partner 'grandmaster'.*novice"):
        embed_partner("tag", "grandmaster")
    with pytest.raises(TypeError, match="is not a partner"):
        embed_partner("tag", 3)


def test_policy_partner_observation_mismatch(tmp_path: Any) -> None:
    import torch as th
    from stable_baselines3 import PPO

    th.set_num_threads(1)
    model = PPO("MlpPolicy", SpacesEnv(18, 5), n_steps=16, batch_size=16, device="cpu")
    model.save(tmp_path / "spread3.zip")
    partner = PolicyPartner.load(str(tmp_path / "spread3.zip"))
    with pytest.raises(
        ValueError, match=r"observation space .*\(18,\).* does not match seat 'adversary_0': expected shape \(12,\)"
    ):
        embed_partner("tag", partner)


def test_missing_ai_action() -> None:
    env = embed_partner("spread", "expert", N=3, max_cycles=5)
    env.reset(seed=0)
    with pytest.raises(KeyError, match=r"agent_2"):
        env.step({"agent_1": 0})


def _put_on_target(game: str, env) -> None:
    """Make the next step a success: the human touches the prey (Tag), or every landmark is covered
    with the human on its own (Spread), which is what mpe2 v4's terminate_on_success tests."""
    embedded = env.unwrapped.embedded
    world = embedded.game.env.unwrapped.world
    human = next(a for a in world.agents if a.name == embedded.human_seat)
    if game == "tag":
        placements = {human: next(a for a in world.agents if not a.adversary).state.p_pos}
    else:
        preferred = embedded.game.preferred_landmark
        others = [lm for i, lm in enumerate(world.landmarks) if i != preferred]
        rest = [a for a in world.agents if a is not human]
        placements = {
            human: world.landmarks[preferred].state.p_pos,
            **{a: lm.state.p_pos for a, lm in zip(rest, others, strict=True)},
        }
    for agent, target in placements.items():
        agent.state.p_pos = target + 0.01  # touching, not coincident (mpe2's contact force divides by the distance)
        agent.state.p_vel = np.zeros_like(agent.state.p_vel)


@pytest.mark.parametrize("game", ["tag", "spread"])
def test_time_limit_is_a_truncation_even_on_a_success(game: str) -> None:
    """mpe2 v4 reports success on the final cycle as termination when terminate_on_success is on:
    ours keeps it off, so the last step of every episode is a truncation (bootstrapped by SB3)."""
    import wrappers  # noqa: F401  (registers the ids)

    max_cycles = 4
    env = gym.make(f"rlhg/{game.capitalize()}-v0", partner="novice", max_cycles=max_cycles)
    env.reset(seed=0)
    for step in range(1, max_cycles + 1):
        if step == max_cycles:
            _put_on_target(game, env)
        _, _, terminated, truncated, info = env.step(0)
        assert (terminated, truncated) == (False, step == max_cycles), step
    assert np.asarray(info["human_reward"]).sum() > 0  # the last step was a success for the human

    # and through the SB3 vec env: done, with TimeLimit.truncated, so PPO bootstraps it
    from stable_baselines3.common.env_util import make_vec_env

    vec = make_vec_env(f"rlhg/{game.capitalize()}-v0", n_envs=1, seed=0, env_kwargs={"partner": "novice", "max_cycles": 3})
    vec.reset()
    for step in range(1, 4):
        if step == 3:
            _put_on_target(game, vec.envs[0])
        _, _, dones, infos = vec.step(np.array([0]))
    assert dones[0] and infos[0]["TimeLimit.truncated"] is True
    assert "terminal_observation" in infos[0]
