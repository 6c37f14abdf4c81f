"""The README's commands are the ones CI runs."""

import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    blocks = re.findall(r"```bash\n(.*?)\n```", (ROOT / "README.md").read_text(), flags=re.S)
    assert len(blocks) >= 2, "the README must give the demo command and the test command"
    test_command = blocks[1].strip()
    assert "pytest" in test_command
    ci_lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test_command in ci_lines
    assert "scripts/quickstart.py" in blocks[0]


def readme_python_snippet() -> str:
    """The README's first Python block under "## Use": the snippet a new user runs verbatim."""
    use = (ROOT / "README.md").read_text().split("\n## Use\n", 1)[1]
    return re.search(r"```python\n(.*?)\n```", use, flags=re.S).group(1)


@pytest.mark.trains
def test_the_readme_snippet_runs_and_evaluates_every_agent(tmp_path):
    """The snippet exactly as the README gives it, but for its one step budget, ``STEPS``, made small."""
    snippet = readme_python_snippet()
    budget = re.findall(r"^STEPS = [0-9_]+ ", snippet, flags=re.M)
    assert len(budget) == 1, "the snippet's step budget is one named variable, STEPS"
    script = tmp_path / "snippet.py"
    script.write_text(snippet.replace(budget[0], "STEPS = 1_000 "))
    result = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    printed = re.findall(r"^ *(.+?): task return (-?[0-9.]+), human return (-?[0-9.]+)$", result.stdout, flags=re.M)
    assert [name for name, _, _ in printed] == ["pi_0", "PPO continued", "HRE", "RLHG"]
    assert (tmp_path / "pi0.zip").is_file() and (tmp_path / "rlhg_agent.zip").is_file()
