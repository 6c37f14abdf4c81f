"""Scripted partners differ measurably by skill; policy partners load from SB3 zips without unpickling."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from helpers import SpacesEnv
from stable_baselines3 import PPO

from wrappers import PolicyPartner, embed_partner
from wrappers.partners import KAZArcherPartner, SpreadGoerPartner, TagChaserPartner

th.set_num_threads(1)

# (game, settings, idle AI action, episodes): the AI seat idles so the score is the partner's own
SKILL_CASES = [
    ("spread", {"max_cycles": 25}, 0, 40),
    ("tag", {"max_cycles": 100, "prey_max_speed": 0.7}, 0, 25),
    ("kaz", {"max_cycles": 900}, 5, 6),
]


def human_score(game: str, level: str, settings: dict, idle: int, episodes: int) -> np.ndarray:
    """Per-episode human-goal totals of a partner level, on seeds 0..episodes-1."""
    env = embed_partner(game, level, **settings)
    totals = []
    for ep in range(episodes):
        env.reset(seed=ep)
        total = 0.0
        while env.agents:
            _, _, _, _, infos = env.step(dict.fromkeys(env.agents, idle))
            total += float(next(iter(infos.values()))["human_reward"][0]) if infos else 0.0
        totals.append(total)
    return np.array(totals)


@pytest.mark.parametrize(("game", "settings", "idle", "episodes"), SKILL_CASES, ids=[c[0] for c in SKILL_CASES])
def test_skill_ordering(game: str, settings: dict, idle: int, episodes: int) -> None:
    scores = {level: human_score(game, level, settings, idle, episodes) for level in ("expert", "novice", "random")}
    expert, novice, rand = (scores[k].mean() for k in ("expert", "novice", "random"))
    assert expert >= 2 * novice, scores
    assert novice >= rand, scores
    assert novice > 0 and expert > 0


@pytest.mark.parametrize("cls", [KAZArcherPartner, TagChaserPartner, SpreadGoerPartner])
def test_skills_differ_in_the_documented_knobs(cls: type) -> None:
    expert, novice = cls.SKILLS["expert"], cls.SKILLS["novice"]
    assert cls("novice").skill == novice
    assert novice.reaction_delay > expert.reaction_delay
    assert novice.aim_noise > expert.aim_noise
    assert novice.action_noise > expert.action_noise
    assert novice.idle_prob > expert.idle_prob


def test_reaction_delay_uses_old_observation() -> None:
    # with a delay of 2, the partner reacts to the observation from 2 steps ago
    class Echo(KAZArcherPartner):
        def act(self, obs: np.ndarray, seen: np.ndarray) -> int:
            return 10 * int(obs[0, 0]) + int(seen[0, 0])

    partner = Echo("novice")
    partner.skill = type(partner.skill)(reaction_delay=2)
    partner._history = type(partner._history)(maxlen=3)
    partner.reset(0)
    seen = [partner(np.full((23, 5), float(t)), {}) for t in range(6)]
    assert seen == [0, 10, 20, 31, 42, 53]  # now + seen 2 steps ago


def test_kaz_expert_aims_at_the_nearest_zombie() -> None:
    # archer at the bottom, heading up; a zombie straight above -> shoot; one to the right -> turn clockwise
    obs = np.zeros((23, 5))
    obs[0] = [0, 400 / 1280, 600 / 720, 0.0, -1.0]
    obs[-1] = [0.3, 1.5 / 1280, -300 / 720, 0.0, 1.0]
    partner = KAZArcherPartner("expert")
    partner.reset(0)
    assert partner(obs, {}) == 4
    obs[-1, 1] = 200 / 1280
    assert partner(obs, {}) == 3  # TURN_CW = Vector2.rotate(+10): towards +x when heading up (y down)


def test_policy_partner_load_matches_model(tmp_path: Any) -> None:
    model = PPO("MlpPolicy", SpacesEnv(12, 5), policy_kwargs={"net_arch": [16, 16]}, seed=0, device="cpu")
    path = tmp_path / "tag_agent.zip"
    model.save(path)
    partner = PolicyPartner.load(str(path))
    obs = np.random.default_rng(0).normal(size=(50, 12)).astype(np.float32)
    ours = [partner(o, {}) for o in obs]
    theirs = [int(model.predict(o, deterministic=True)[0]) for o in obs]
    assert ours == theirs
    # and it plays the human's seat in Tag (predator obs are 12-dim, Discrete(5))
    env = embed_partner("tag", partner, max_cycles=10)
    env.reset(seed=0)
    while env.agents:
        env.step({"adversary_1": 0})


def test_a_recurrent_policy_partner_carries_its_lstm_state_and_starts_afresh_each_episode(tmp_path: Any) -> None:
    from sb3_contrib import RecurrentPPO

    model = RecurrentPPO("MlpLstmPolicy", SpacesEnv(12, 5), policy_kwargs={"lstm_hidden_size": 8}, seed=0, device="cpu")
    with th.no_grad():  # large weights, so the state changes the actions
        for parameter in model.policy.parameters():
            parameter.mul_(4.0)
    path = tmp_path / "tag_lstm.zip"
    model.save(path)
    partner = PolicyPartner.load(str(path))
    assert partner.recurrent and "recurrent" in repr(partner)
    obs = np.random.default_rng(0).normal(size=(40, 12)).astype(np.float32) * 3

    def reference(observations: np.ndarray, carry: bool = True) -> list[int]:  # RecurrentPPO's own predict
        state, start, actions = None, np.ones(1, dtype=bool), []
        for o in observations:
            action, state = model.predict(o, state=state, episode_start=start, deterministic=True)
            actions.append(int(action))
            start = np.array([not carry])
        return actions

    partner.reset(seed=0)
    ours = [partner(o, {}) for o in obs]
    assert ours == reference(obs) and ours != reference(obs, carry=False)  # the state is carried, and it matters
    [partner(o, {}) for o in obs[::-1]]
    assert [partner(o, {}) for o in obs] != ours  # without a reset the state goes on
    partner.reset(seed=0)  # a reset starts afresh
    assert [partner(o, {}) for o in obs] == ours
    # fresh(): another game with its own state over the same weights
    one, two = partner.fresh(), partner.fresh()
    assert one.policy is two.policy
    for o in obs[:20]:
        one(o, {})
    assert [two(o, {}) for o in obs] == ours
    # sampled actions come from the partner's own seeded sampler
    sampler = PolicyPartner.load(str(path), deterministic=False)
    draws = []
    for _ in range(2):
        sampler.reset(seed=3)
        draws.append([sampler(o, {}) for o in obs])
    assert draws[0] == draws[1] and len(set(draws[0])) > 1


def test_each_env_of_a_vec_env_gets_its_own_copy_of_a_recurrent_partner(tmp_path: Any) -> None:
    from sb3_contrib import RecurrentPPO
    from stable_baselines3.common.env_util import make_vec_env

    model = RecurrentPPO("MlpLstmPolicy", SpacesEnv(12, 5), policy_kwargs={"lstm_hidden_size": 8}, seed=0, device="cpu")
    model.save(tmp_path / "lstm.zip")
    recurrent = PolicyPartner.load(str(tmp_path / "lstm.zip"))
    env = make_vec_env("rlhg/Tag-v0", n_envs=2, env_kwargs={"partner": recurrent, "max_cycles": 5})
    seats = [inner.embedded.partner for inner in env.get_attr("unwrapped")]
    assert seats[0] is not seats[1] and seats[0] is not recurrent and seats[0].policy is recurrent.policy
    PPO("MlpPolicy", SpacesEnv(12, 5), device="cpu").save(tmp_path / "ff.zip")
    feed_forward = PolicyPartner.load(str(tmp_path / "ff.zip"))
    env = make_vec_env("rlhg/Tag-v0", n_envs=2, env_kwargs={"partner": feed_forward, "max_cycles": 5})
    assert all(inner.embedded.partner is feed_forward for inner in env.get_attr("unwrapped"))


def test_policy_partner_never_unpickles(tmp_path: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    model = PPO("MlpPolicy", SpacesEnv(12, 5), policy_kwargs={"net_arch": [8], "activation_fn": th.nn.ReLU}, device="cpu")
    path = tmp_path / "relu.zip"
    model.save(path)
    import cloudpickle

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("cloudpickle.loads was called")

    monkeypatch.setattr(cloudpickle, "loads", refuse)
    # activation_fn makes SB3 pickle policy_kwargs: they must be given explicitly
    with pytest.raises(ValueError, match="policy_kwargs are stored pickled"):
        PolicyPartner.load(str(path))
    partner = PolicyPartner.load(str(path), policy_kwargs={"net_arch": [8], "activation_fn": th.nn.ReLU})
    obs = np.ones(12, np.float32)
    assert partner(obs, {}) == int(model.predict(obs, deterministic=True)[0])


def test_policy_partner_with_gate(tmp_path: Any) -> None:
    # an agent trained in the gated single-AI view (obs 12 + 1) can fill the human's seat with gate=0
    model = PPO("MlpPolicy", gym.make("rlhg/Tag-v0", beta=0.5, filler="random"), n_steps=16, batch_size=16, device="cpu")
    path = tmp_path / "gated.zip"
    model.save(path)
    with pytest.raises(ValueError, match=r"expected shape \(12,\).*task gate needs gate="):
        embed_partner("tag", PolicyPartner.load(str(path)))
    filler = PolicyPartner.load(str(path), gate=0.0)
    env = embed_partner("tag", "expert", beta=0.0, filler=filler, max_cycles=5)
    env.reset(seed=0)
    while env.agents:
        env.step({"adversary_1": 0})


def test_policy_partner_action_space_mismatch(tmp_path: Any) -> None:
    model = PPO("MlpPolicy", SpacesEnv(12, 6), device="cpu")
    model.save(tmp_path / "six.zip")
    with pytest.raises(
        ValueError, match=r"action space Discrete\(6\) does not match seat 'adversary_0': expected Discrete\(5\)"
    ):
        embed_partner("tag", PolicyPartner.load(str(tmp_path / "six.zip")))


def test_random_partner_is_seeded() -> None:
    env = embed_partner("spread", "random", max_cycles=10)

    def positions(seed: int) -> list:
        env.reset(seed=seed)
        out = []
        while env.agents:
            env.step({"agent_1": 0})
            out.append(env.game.env.unwrapped.world.agents[0].state.p_pos.copy())
        return out

    np.testing.assert_array_equal(positions(3), positions(3))


def test_stochastic_policy_partner_is_seeded_and_leaves_torch_rng_alone(tmp_path: Any) -> None:
    model = PPO("MlpPolicy", SpacesEnv(12, 5), seed=0, device="cpu")
    model.save(tmp_path / "m.zip")
    partner = PolicyPartner.load(str(tmp_path / "m.zip"), deterministic=False)
    obs = np.zeros(12, np.float32)

    def draws(seed: int) -> list[int]:
        partner.reset(seed)
        return [partner(obs, {}) for _ in range(40)]

    th.manual_seed(123)
    expected_next = th.rand(1)
    th.manual_seed(123)
    first = draws(1)
    assert th.rand(1) == expected_next  # the learner's torch stream is untouched
    assert draws(1) == first and draws(2) != first
    assert len(set(first)) > 1  # an untrained policy is near uniform: it really samples


class _Counter:
    """A partner that plays 0, 1, 2, ... and remembers its resets."""

    def __init__(self) -> None:
        self.t, self.seeds = 0, []

    def reset(self, seed: int | None = None) -> None:
        self.t = 0
        self.seeds.append(seed)

    def __call__(self, obs: Any, info: dict) -> int:
        self.t += 1
        return self.t % 5


def test_noisy_partner_replaces_the_given_share_of_actions_and_reseeds_reproducibly() -> None:
    from wrappers import NoisyPartner

    partner = NoisyPartner(_Counter(), epsilon=0.25, n_actions=5)
    runs = []
    for _ in range(2):
        partner.reset(7)
        runs.append([partner(None, {}) for _ in range(4000)])
    assert runs[0] == runs[1] and partner.partner.seeds == [8, 8]  # the wrapped partner is reseeded too
    replaced = np.mean([action != (t + 1) % 5 for t, action in enumerate(runs[0])])
    assert 0.17 < replaced < 0.23  # 0.25 random, of which 1/5 happen to agree
    assert [NoisyPartner(_Counter(), 0.0, 5)(None, {}) for _ in range(3)] == [1, 1, 1]  # a fresh one each time
    with pytest.raises(ValueError, match=r"epsilon=1\.5 is out of range"):
        NoisyPartner(_Counter(), 1.5, 5)


class _Constant(_Counter):
    """A partner that always plays ``action``."""

    def __init__(self, action: int) -> None:
        super().__init__()
        self.action = action

    def __call__(self, obs: Any, info: dict) -> int:
        return self.action


def test_a_partner_pool_draws_one_member_per_episode_evenly_and_reproducibly() -> None:
    from wrappers import PartnerPool

    members = [_Constant(a) for a in range(3)]
    pool = PartnerPool(members, names=["a", "b", "c"])
    drawn = []
    for episode in range(600):
        pool.reset(episode)
        actions = {pool(None, {}) for _ in range(5)}
        assert actions == {pool.index} and pool.current is members[pool.index]  # one member a whole episode
        drawn.append(pool.current_name)
    counts = [drawn.count(name) for name in "abc"]
    assert all(160 < count < 240 for count in counts), counts  # 200 each, give or take 3 s.d.
    assert sum(len(m.seeds) for m in members) == 600 and {s for m in members for s in m.seeds} == set(range(1, 601))
    again = []
    for episode in range(600):
        pool.reset(episode)
        again.append(pool.current_name)
    assert again == drawn
    assert repr(pool) == "PartnerPool([a, b, c])" and pool.keeps_episode_state


def test_a_partner_pool_passed_to_a_vec_env_is_copied_for_each_env(tmp_path: Any) -> None:
    from stable_baselines3.common.env_util import make_vec_env

    from wrappers import PartnerPool

    PPO("MlpPolicy", SpacesEnv(12, 5), device="cpu").save(tmp_path / "ff.zip")
    stateless = PolicyPartner.load(str(tmp_path / "ff.zip"))
    pool = PartnerPool([stateless, TagChaserPartner("novice")])
    env = make_vec_env("rlhg/Tag-v0", n_envs=2, env_kwargs={"partner": pool, "max_cycles": 5})
    seats = [inner.embedded.partner for inner in env.get_attr("unwrapped")]
    # which member plays is one game's: each env has its own pool, over the same (stateless) members
    assert seats[0] is not seats[1] and pool not in seats and seats[0].partners[0] is stateless


def test_a_partner_pool_refuses_bad_members() -> None:
    from wrappers import PartnerPool

    with pytest.raises(ValueError, match="at least one partner, got none"):
        PartnerPool([])
    with pytest.raises(TypeError, match=r"member 3 is not a partner: expected __call__\(obs, info\) and reset"):
        PartnerPool([_Counter(), 3])
    with pytest.raises(ValueError, match="got 2 partners but 1 names"):
        PartnerPool([_Counter(), _Counter()], names=["one"])


@pytest.mark.parametrize("cls", [KAZArcherPartner, TagChaserPartner])
def test_held_out_skills_are_real_levels_unlike_the_training_ones(cls: type) -> None:
    sluggish, erratic = cls("sluggish").skill, cls("erratic").skill
    trained = {cls.SKILLS["novice"], cls.SKILLS["expert"]}
    assert sluggish not in trained and erratic not in trained
    assert sluggish.reaction_delay > cls.SKILLS["novice"].reaction_delay and sluggish.aim_noise < erratic.aim_noise
    assert erratic.idle_prob == 0 and erratic.action_noise > cls.SKILLS["novice"].action_noise


def test_no_config_trains_with_a_held_out_partner() -> None:
    import pathlib

    import yaml

    held_out = {"sluggish", "erratic", "h_proxy_noisy", "h_proxy"}
    root = pathlib.Path(__file__).resolve().parents[2] / "zoo_configs"
    for path in root.rglob("*.yml"):
        for env_id, entry in (yaml.safe_load(path.read_text()) or {}).items():
            kwargs = (entry or {}).get("env_kwargs") or {}
            used = {kwargs.get("partner"), kwargs.get("filler")}
            assert not used & held_out, f"{path.name}: {env_id} trains with a held-out partner {used & held_out}"


def test_overcooked_noisy_h_proxy_is_the_clone_with_random_keys() -> None:
    from wrappers import NoisyPartner

    env = gym.make("rlhg/Overcooked-cramped_room-v0", partner="h_proxy_noisy")
    partner = env.unwrapped.embedded.partner
    assert isinstance(partner, NoisyPartner) and isinstance(partner.partner, PolicyPartner)
    assert partner.epsilon == 0.25 and partner.n_actions == env.action_space.n
    env.close()
