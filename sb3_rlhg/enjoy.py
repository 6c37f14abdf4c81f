"""``python -m sb3_rlhg.enjoy``: rl-zoo3's enjoy script (same flags) for RLHG/HRE/PPO runs on the project's games."""

from sb3_rlhg.cli_help import print_help_if_asked


def main() -> None:
    """Replay a run; ``--help`` is printed before torch, SB3 and the games are imported (they take seconds)."""
    print_help_if_asked("enjoy")
    from sb3_rlhg.zoo import enjoy

    enjoy()


if __name__ == "__main__":
    main()
