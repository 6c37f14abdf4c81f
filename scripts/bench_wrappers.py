"""See :mod:`wrappers.vec.bench`: ``.venv/bin/python scripts/bench_wrappers.py --help``."""

from wrappers.vec.bench import main

if __name__ == "__main__":
    main()
