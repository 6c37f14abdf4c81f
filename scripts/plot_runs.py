"""See :mod:`sb3_rlhg.zoo.plots`: ``.venv/bin/python scripts/plot_runs.py --help``."""

from sb3_rlhg.zoo.plots import main

if __name__ == "__main__":
    main()
