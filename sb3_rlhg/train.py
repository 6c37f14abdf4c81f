"""``python -m sb3_rlhg.train``: rl-zoo3's train script (same flags), with ``--algo rlhg``/``hre`` and the project's games."""

from sb3_rlhg.cli_help import print_help_if_asked


def main() -> None:
    """Train; ``--help`` is printed before torch, SB3 and the games are imported (they take seconds)."""
    print_help_if_asked("train")
    from sb3_rlhg.zoo import train

    train()


if __name__ == "__main__":
    main()
