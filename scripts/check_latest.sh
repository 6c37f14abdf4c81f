#!/usr/bin/env bash
# The canary: a throwaway venv with the newest releases pyproject.toml allows (no lock), then the fast
# suite (ruff and the README's pytest command). Run it before refreshing constraints/lock.txt
# (scripts/lock.sh runs it and freezes on success) and when a dependency announces a release.
#   bash scripts/check_latest.sh [VENV_DIR]     (default: a new temporary directory, removed at the end)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
VENV="${1:-}"
if [ -z "$VENV" ]; then
  VENV="$(mktemp -d)/venv"
  trap 'rm -rf "$(dirname "$VENV")"' EXIT
fi
PIP=("$VENV/bin/python" -m pip install --quiet --disable-pip-version-check)
# pip warns about every absent local index folder of this machine's pip config: keep pip's other messages
pip_install() { "${PIP[@]}" "$@" 2> >(grep -v "^WARNING: Location '.*' is ignored" >&2); }
step() { echo "[check_latest $(date +%H:%M:%S)] $*"; }

step "1/4 throwaway venv $VENV"
"$PYTHON" -m venv "$VENV"
pip_install --upgrade pip setuptools
step "2/4 PyTorch CPU build (constraints/cpu.txt), so nothing pulls a CUDA build"
pip_install -c constraints/cpu.txt torch
step "3/4 the newest releases pyproject.toml allows"
pip_install -c constraints/cpu.txt --upgrade --upgrade-strategy eager -e ".[dev]"
pip_install --no-deps overcooked-ai==1.1.0
"$VENV/bin/python" -m pip freeze --exclude-editable | grep -iE '^(stable.baselines3|sb3.contrib|gymnasium|pettingzoo|supersuit|mpe2|torch|numpy|rl.zoo3)==' | tr '\n' ' '
echo
step "4/4 ruff and the fast suite (the README's test command, without the setup)"
"$VENV/bin/ruff" check .
OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 "$VENV/bin/python" -m pytest -n 2 -q
step "passed with the newest allowed releases"
