"""The memory study (LSTM against feed-forward teammates on a partially observable Tag): see
:mod:`sb3_rlhg.study.memory` (``--help``)."""

from sb3_rlhg.study.memory import main

if __name__ == "__main__":
    main()
