"""See :mod:`wrappers.play.sessions`: ``.venv/bin/python scripts/summarize_sessions.py --help``."""

from wrappers.play.sessions import main

if __name__ == "__main__":
    main()
