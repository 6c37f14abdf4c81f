"""See :mod:`sb3_rlhg.study.diagnostics.gate_sweep`: ``.venv/bin/python scripts/diagnose_gate.py --help``."""

from sb3_rlhg.study.diagnostics.gate_sweep import main

if __name__ == "__main__":
    main()
