#!/usr/bin/env bash
# Create .venv and install sb3-rlhg with its dev tools, at the tested versions of constraints/lock.txt
# (made by scripts/lock.sh). Idempotent: a second run is fast.
# torch is installed first, from the lock's CPU build, so that stable-baselines3's bare `torch`
# requirement resolves against it instead of pulling a multi-GB CUDA build.
# --browser also installs Debian's chromium and chromium-driver if missing (the browser play kit's test drives
# them; apt-get needs root, or sudo).
set -euo pipefail
BROWSER=0
for arg in "$@"; do
  case "$arg" in
    --browser) BROWSER=1 ;;
    *) echo "setup.sh: unknown option $arg (expected --browser)" >&2; exit 2 ;;
  esac
done
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
LOCK="${LOCK:-constraints/lock.txt}"
PIP=(.venv/bin/python -m pip install --quiet --disable-pip-version-check)
# pip warns about every absent local index folder of this machine's pip config: keep pip's other messages
pip_install() { "${PIP[@]}" "$@" 2> >(grep -v "^WARNING: Location '.*' is ignored" >&2); }
step() { echo "[setup $(date +%H:%M:%S)] $*"; }

# The times in the step messages: measured in an empty clone on an idle 2-core machine with an empty pip cache,
# 2026-12-18 (docs/dependencies.md: 1 min 40 s in all); on a loaded machine they grow several times.
step "1/5 virtual environment .venv ($("$PYTHON" --version)), a few seconds"
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
step "2/5 pip and setuptools at the locked versions ($LOCK), a few seconds"
pip_install -c "$LOCK" pip setuptools
step "3/5 PyTorch, CPU build ($(grep '^torch==' "$LOCK")), about 30 s"
pip_install -c "$LOCK" torch
step "4/5 sb3-rlhg with its dev extra (SB3, PettingZoo, SuperSuit, mpe2, rl-zoo3, ...), about a minute"
# no build isolation: the package is built with the locked setuptools, not the newest; setuptools' banner about
# editable installs says nothing a user of this checkout needs
PYTHONWARNINGS="ignore:Editable installation" pip_install -c "$LOCK" --no-build-isolation -e ".[dev]"
step "5/5 overcooked-ai, without its declared deps, a few seconds"
# wrappers.overcooked uses only overcooked-ai's MDP and data: its declared deps (gym, pygame, ipython) clash
pip_install -c "$LOCK" --no-deps overcooked-ai
if [ "$BROWSER" = 1 ]; then
  if command -v chromium >/dev/null && command -v chromedriver >/dev/null; then
    step "browser: $(chromium --version 2>/dev/null | head -1) and its chromedriver are installed"
  else
    step "browser: installing Debian's chromium and chromium-driver (apt-get, about a minute)"
    SUDO=""
    [ "$(id -u)" = 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium chromium-driver >/dev/null
  fi
fi
step "done: $(.venv/bin/python -m pip freeze --exclude-editable | wc -l) packages in .venv"
