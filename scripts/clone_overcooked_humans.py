"""See :mod:`wrappers.overcooked.clones`: ``.venv/bin/python scripts/clone_overcooked_humans.py --help``."""

from wrappers.overcooked.clones import main

if __name__ == "__main__":
    main()
