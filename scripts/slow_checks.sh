#!/usr/bin/env bash
# The slow checks kept out of the default test suite: the tests marked `slow` (e.g. all 76 Overcooked
# trials replayed step for step) and the learning benchmark on the test game (5 seeds, with the spread).
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/python -m pytest -m slow
.venv/bin/python scripts/benchmark_learning.py "$@"
