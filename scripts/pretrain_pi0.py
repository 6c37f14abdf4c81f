"""Train a game's pi_0 to a plateau and commit it: see :mod:`sb3_rlhg.study.pretrain` (``--help``)."""

from sb3_rlhg.study.pretrain import main

if __name__ == "__main__":
    main()
