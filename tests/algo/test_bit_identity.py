"""
Bit identity: short fixed-seed runs of every training mode end in exactly the state recorded in
``tests/algo/data/final_weights.json`` (sha256 digests of the policy, the human value module, both optimisers, the
human side's RNG and episode buffers, and the last rollout's targets). A change that is meant to be a pure
refactoring must leave every digest as it is.

The runs cover RLHG in each human advantage (with and without Stage I's warm start, with the human critics on PPO's
minibatches and on their own, with dual clip and a KL early stop), HRE, RecurrentRLHG and RecurrentHRE, Stage I and
Stage II, a save/load/continue, on CoinShare with one env ending its episodes by time-limit truncation (the human
return's bootstrap path) and one by termination, with agent-only episodes (``beta < 1``).

The digests depend on the installed torch, Stable-Baselines3, sb3-contrib and NumPy (their kernels and RNG streams):
the fixture records their versions, and the test fails naming them when they differ. They also depend on the CPU
kernels torch picks for the machine (AVX-512 where the CPU has it): the runs are made in a fresh process with ATen,
MKL and oneDNN held to their AVX2 kernels (:data:`KERNELS`), so that any x86-64 machine with AVX2 computes the same
bits. Regenerate the fixture (only at a commit whose behaviour is the reference) with::

    RLHG_REGENERATE_BIT_IDENTITY=1 .venv/bin/python -m pytest -p no:xdist -q tests/algo/test_bit_identity.py
"""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import sb3_contrib
import stable_baselines3
import torch as th
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_rlhg import HRE, RLHG, CoinShareEnv, RecurrentHRE, RecurrentRLHG

FIXTURE = Path(__file__).parent / "data" / "final_weights.json"
REGENERATE = os.environ.get("RLHG_REGENERATE_BIT_IDENTITY") == "1"
#: the CPU kernels the runs use, whatever the CPU: read once, at torch's first kernel, so set before the process starts
#: (on a CPU with AVX-512 the default kernels moved the LSTM runs' digests: docs/findings.md)
KERNELS = {"ATEN_CPU_CAPABILITY": "avx2", "MKL_ENABLE_INSTRUCTIONS": "AVX2", "ONEDNN_MAX_CPU_ISA": "AVX2"}
SMALL = {"n_steps": 32, "batch_size": 32, "n_epochs": 2}
SMALL_LSTM = {**SMALL, "policy_kwargs": {"lstm_hidden_size": 8, "net_arch": [16]}}
HUMAN = {"seed": 5, "primitive_value_timesteps": 64, "primitive_value_epochs": 2, "human_net_arch": [16], "gain_net_arch": [8]}
STAGE_TWO_STEPS = 3 * 32 * 2  # three updates


def versions() -> dict[str, str]:
    return {
        "torch": th.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "sb3_contrib": sb3_contrib.__version__,
        "numpy": np.__version__,
    }


def make_env(seed: int = 11) -> DummyVecEnv:
    """Two CoinShare envs with the task gate and agent-only episodes: one truncated by a time limit before its last
    round (7 of 10 steps), one terminating after its 5 rounds."""
    env = DummyVecEnv(
        [
            lambda: Monitor(gym.wrappers.TimeLimit(CoinShareEnv(n_rounds=10, beta=0.6, task_gate=True), max_episode_steps=7)),
            lambda: Monitor(CoinShareEnv(n_rounds=5, beta=0.6, task_gate=True)),
        ]
    )
    env.seed(seed)
    return env


def pretrained(algo: type, policy: str, **kwargs: Any) -> Any:
    return algo(policy, make_env(seed=0), seed=0, **kwargs).learn(128)


def run_rlhg(**kwargs: Any) -> RLHG:
    return RLHG.from_pretrained(pretrained(PPO, "MlpPolicy", **SMALL), make_env(), **HUMAN, **kwargs).learn(STAGE_TWO_STEPS)


def run_save_load_continue(tmp_path: Path) -> RLHG:
    model = run_rlhg(human_advantage="gain")
    model.save(tmp_path / "model.zip")
    model = RLHG.load(tmp_path / "model.zip", env=make_env(seed=12))
    return model.learn(STAGE_TWO_STEPS, reset_num_timesteps=False)


def run_recurrent(algo: type, **kwargs: Any) -> RecurrentRLHG:
    pi0 = pretrained(RecurrentPPO, "MlpLstmPolicy", **SMALL_LSTM)
    return algo.from_pretrained(pi0, make_env(), **HUMAN, **kwargs).learn(STAGE_TWO_STEPS)


RUNS = {
    "rlhg_gain": lambda tmp: run_rlhg(human_advantage="gain"),
    "rlhg_positive_gain_own_batches": lambda tmp: run_rlhg(human_advantage="positive_gain", human_batch_size=16),
    "rlhg_gain_cold_critic_dual_clip_kl": lambda tmp: run_rlhg(
        human_advantage="gain", warm_start_human_critic=False, dual_clip=3.0, target_kl=0.002, alpha=1.0
    ),
    "rlhg_hre": lambda tmp: RLHG("MlpPolicy", make_env(), human_advantage="hre", **SMALL, **HUMAN).learn(STAGE_TWO_STEPS),
    "hre_from_pretrained_epochs": lambda tmp: HRE.from_pretrained(
        pretrained(PPO, "MlpPolicy", **SMALL), make_env(), human_n_epochs=3, **HUMAN
    ).learn(STAGE_TWO_STEPS),
    "rlhg_save_load_continue": run_save_load_continue,
    "recurrent_rlhg_gain": lambda tmp: run_recurrent(RecurrentRLHG, human_advantage="gain"),
    "recurrent_rlhg_positive_gain": lambda tmp: run_recurrent(RecurrentRLHG, human_advantage="positive_gain"),
    "recurrent_hre": lambda tmp: run_recurrent(RecurrentHRE),
}


def _sha(*chunks: bytes) -> str:
    digest = hashlib.sha256()
    for chunk in chunks:
        digest.update(chunk)
    return digest.hexdigest()


def _tensor_bytes(value: th.Tensor) -> bytes:
    return f"{value.dtype}{tuple(value.shape)}".encode() + value.detach().cpu().contiguous().numpy().tobytes()


def _tensors(state: dict[str, th.Tensor]) -> str:
    """The values in order, not the names: a renamed submodule with the same weights is the same state."""
    return _sha(*(_tensor_bytes(value) for value in state.values()))


def _optimizer(state: dict[str, Any]) -> str:
    chunks = [json.dumps(state["param_groups"], sort_keys=True, default=str).encode()]
    for index in sorted(state["state"]):
        for key, value in sorted(state["state"][index].items()):
            chunks.append(key.encode() + (_tensor_bytes(value) if isinstance(value, th.Tensor) else repr(value).encode()))
    return _sha(*chunks)


def _array(*arrays: Any) -> str:
    return _sha(*(np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes() for a in arrays))


def state_digests(model: Any) -> dict[str, str]:
    """A digest per part of the final state, so that a failure says which part moved."""
    buffer = model.rollout_buffer
    return {
        "policy": _tensors(model.policy.state_dict()),
        "policy_optimizer": _optimizer(model.policy.optimizer.state_dict()),
        "human_value": _tensors(model.human_value.state_dict()),
        "human_optimizer": _optimizer(model.human_value.optimizer.state_dict()),
        "human_rng": _sha(json.dumps(model._human_rng.bit_generator.state, sort_keys=True).encode()),
        "human_episode_returns": _array(list(model.human_ep_info_buffer), model._episode_human_return),
        "agent_only_returns": _array(list(model.agent_only_ep_info_buffer)),
        "last_rollout": _array(buffer.advantages, buffer.returns, buffer.human_returns, buffer.gains, buffer.human_rewards),
        "counters": _sha(repr((model.num_timesteps, model._n_updates, model._episode_num)).encode()),
    }


def _fixture() -> dict[str, Any]:
    return json.loads(FIXTURE.read_text()) if FIXTURE.exists() else {"versions": versions(), "runs": {}}


def all_digests(out: Path) -> dict[str, Any]:
    """Every run's digests and the kernels torch used, made in this process (see :func:`digests`)."""
    th.set_num_threads(1)
    runs = {}
    for name, run in RUNS.items():
        (out / name).mkdir()
        runs[name] = state_digests(run(out / name))
    return {"cpu_capability": th.backends.cpu.get_cpu_capability(), "runs": runs}


@pytest.fixture(scope="module")
def digests(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """:func:`all_digests` in a fresh process with :data:`KERNELS` set."""
    out = tmp_path_factory.mktemp("bit_identity")
    command = [sys.executable, __file__, str(out)]
    subprocess.run(command, check=True, env={**os.environ, **KERNELS}, cwd=Path(__file__).parents[2], timeout=600)
    made = json.loads((out / "digests.json").read_text())
    assert made["cpu_capability"] == "AVX2", f"the runs used torch's {made['cpu_capability']} kernels, not AVX2"
    return made["runs"]


@pytest.mark.parametrize("name", sorted(RUNS))
def test_final_state_is_bit_identical(name, digests):
    digests = digests[name]
    if REGENERATE:
        fixture = _fixture()
        fixture["versions"] = versions()
        fixture["runs"][name] = digests
        FIXTURE.parent.mkdir(exist_ok=True)
        FIXTURE.write_text(json.dumps(fixture, indent=1, sort_keys=True) + "\n")
        return
    fixture = _fixture()
    assert fixture["versions"] == versions(), (
        f"the fixture was made with {fixture['versions']}, this environment has {versions()}: the digests are only "
        "comparable with the same versions (regenerate at a reference commit, see this module's docstring)"
    )
    assert name in fixture["runs"], f"no digests for {name!r} in {FIXTURE}: regenerate (see this module's docstring)"
    expected = fixture["runs"][name]
    moved = sorted(part for part in expected if digests.get(part) != expected[part])
    assert not moved, f"{name}: these parts of the final state differ from the fixture's: {moved}"


def test_the_runs_take_every_path():
    """The fixture's runs are not vacuous: the time limit truncates, agent-only episodes occur, and the modes differ."""
    fixture = _fixture()
    env = make_env()
    env.reset()
    truncated = terminated = agent_only = 0
    for _ in range(40):
        _, _, dones, infos = env.step(np.zeros(2, dtype=np.int64))
        for done, info in zip(dones, infos, strict=True):
            truncated += bool(done and info.get("TimeLimit.truncated"))
            terminated += bool(done and not info.get("TimeLimit.truncated"))
            agent_only += not info["human_present"]
    assert truncated > 0 and terminated > 0 and agent_only > 0
    policies = {run["policy"] for run in fixture["runs"].values()}
    assert len(policies) == len(RUNS) == len(fixture["runs"])


if __name__ == "__main__":  # the runs of the ``digests`` fixture, in their own process
    folder = Path(sys.argv[1])
    (folder / "runs").mkdir()
    (folder / "digests.json").write_text(json.dumps(all_digests(folder / "runs")))
