#!/usr/bin/env bash
# Create .venv and install sb3-rlhg with its dev tools. Idempotent: a second run is fast.
# torch is installed first, pinned to the CPU build (constraints/cpu.txt), so that
# stable-baselines3's bare `torch` requirement resolves against it instead of a CUDA build.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -c constraints/cpu.txt torch
.venv/bin/python -m pip install --quiet -c constraints/cpu.txt -e ".[dev]"
# Overcooked (wrappers.overcooked) uses only overcooked-ai's MDP and data: its declared deps (gym, pygame, ipython) clash
.venv/bin/python -m pip install --quiet --no-deps overcooked-ai==1.1.0
