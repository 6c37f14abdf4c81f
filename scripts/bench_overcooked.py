"""See :mod:`wrappers.overcooked.bench`: ``.venv/bin/python scripts/bench_overcooked.py --help``."""

from wrappers.overcooked.bench import main

if __name__ == "__main__":
    main()
