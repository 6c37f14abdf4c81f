"""See :mod:`sb3_rlhg.study.diagnostics.behaviour`: ``.venv/bin/python scripts/diagnose_behaviour.py --help``."""

from sb3_rlhg.study.diagnostics.behaviour import main

if __name__ == "__main__":
    main()
