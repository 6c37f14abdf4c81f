"""Diagnostics of the study, each a ``main()`` behind a thin ``scripts/diagnose_*.py``, writing a JSON under ``results/``."""
