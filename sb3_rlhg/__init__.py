"""sb3-rlhg: RLHG (Reinforcement Learning from Human Gain) for Stable-Baselines3."""

from sb3_rlhg.envs import CoinShareEnv, register_envs
from sb3_rlhg.recurrent import RecurrentHRE, RecurrentRLHG
from sb3_rlhg.rlhg import HRE, RLHG

register_envs()

__all__ = ["HRE", "RLHG", "CoinShareEnv", "RecurrentHRE", "RecurrentRLHG"]
__version__ = "0.1.0"
