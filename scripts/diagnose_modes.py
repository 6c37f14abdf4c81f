"""See :mod:`sb3_rlhg.study.diagnostics.modes`: ``.venv/bin/python scripts/diagnose_modes.py --help``."""

from sb3_rlhg.study.diagnostics.modes import main

if __name__ == "__main__":
    main()
