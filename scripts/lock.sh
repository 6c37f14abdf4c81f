#!/usr/bin/env bash
# Refresh constraints/lock.txt, the exact versions scripts/setup.sh and CI install: build a venv with the
# newest releases pyproject.toml allows and run the fast suite there (scripts/check_latest.sh); only if it
# passes, freeze that venv into the lock. Commit the lock with the change that needed it.
set -euo pipefail
cd "$(dirname "$0")/.."
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
bash scripts/check_latest.sh "$WORK/venv"
{
  echo "# The tested set: every package the suite passed with (scripts/lock.sh, $(date -u +%Y-%m-%d),"
  echo "# $("$WORK/venv/bin/python" --version), $(uname -m)). Regenerate with scripts/lock.sh; do not edit by hand."
  # the local label (+cpu) is dropped: torch==2.13.0 matches the CPU wheel on disk and on PyTorch's index
  "$WORK/venv/bin/python" -m pip freeze --all --exclude-editable | sed -E 's/^(torch==[^+]*)\+.*/\1/' | LC_ALL=C sort -f
} > constraints/lock.txt
echo "[lock] constraints/lock.txt: $(grep -vc '^#' constraints/lock.txt) packages"
