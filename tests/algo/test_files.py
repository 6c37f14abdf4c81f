"""Atomic writes: a crash mid-write leaves the old file whole and no temporary behind; the file gets open()'s mode."""

import json
import os
import stat

import pytest

from sb3_rlhg.files import atomic_open, write_json_atomic


def test_a_crash_mid_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "summary.json"
    write_json_atomic(path, {"run": 1})
    with pytest.raises(RuntimeError, match="killed"), atomic_open(path, "w") as file:
        file.write('{"run": 2, "half')
        raise RuntimeError("killed")
    assert json.loads(path.read_text()) == {"run": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_written_files_get_the_permissions_open_would_give(tmp_path):
    umask = os.umask(0o022)
    try:
        write_json_atomic(tmp_path / "report.json", {})
        (tmp_path / "plain.json").write_text("{}")
    finally:
        os.umask(umask)
    modes = {name: stat.S_IMODE((tmp_path / name).stat().st_mode) for name in ("report.json", "plain.json")}
    assert modes["report.json"] == modes["plain.json"] == 0o644
