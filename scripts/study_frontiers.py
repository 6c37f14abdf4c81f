"""Study v2, the trade-off frontiers: see :mod:`sb3_rlhg.study.tradeoff` (``--help``)."""

from sb3_rlhg.study.tradeoff import main

if __name__ == "__main__":
    main()
