"""See :mod:`wrappers.play.session`: ``.venv/bin/python scripts/play.py --help``."""

from wrappers.play.session import main

if __name__ == "__main__":
    main()
