"""``python -m sb3_rlhg.enjoy``: rl-zoo3's enjoy script (same flags) for RLHG/HRE/PPO runs on the project's games."""

from sb3_rlhg.zoo import enjoy

if __name__ == "__main__":
    enjoy()
