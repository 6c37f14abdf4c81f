"""See :mod:`wrappers.demos.record`: ``.venv/bin/python scripts/record_demos.py --help``."""

from wrappers.demos.record import main

if __name__ == "__main__":
    main()
