"""``python -m sb3_rlhg.train``: rl-zoo3's train script (same flags), with ``--algo rlhg``/``hre`` and the project's games."""

from sb3_rlhg.zoo import train

if __name__ == "__main__":
    train()
