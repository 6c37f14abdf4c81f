"""sb3-rlhg: RLHG (Reinforcement Learning from Human Gain) for Stable-Baselines3."""

import importlib
from typing import TYPE_CHECKING, Any

from sb3_rlhg.envs import CoinShareEnv, register_envs

if TYPE_CHECKING:
    from sb3_rlhg.recurrent import RecurrentHRE, RecurrentRLHG
    from sb3_rlhg.rlhg import HRE, RLHG

register_envs()

# The algorithms import torch and SB3 (seconds): imported on first use, so that the CLIs' --help shows at once.
_ALGORITHMS = {
    "HRE": "sb3_rlhg.rlhg",
    "RLHG": "sb3_rlhg.rlhg",
    "RecurrentHRE": "sb3_rlhg.recurrent",
    "RecurrentRLHG": "sb3_rlhg.recurrent",
}


def __getattr__(name: str) -> Any:
    if name not in _ALGORITHMS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_ALGORITHMS[name]), name)
    globals()[name] = value
    return value


__all__ = ["HRE", "RLHG", "CoinShareEnv", "RecurrentHRE", "RecurrentRLHG"]
__version__ = "0.1.0"
