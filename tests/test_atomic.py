"""Result files are written whole or not at all, with ordinary permissions (beans/atomic.py)."""
import os
import stat

import pytest

from beans.atomic import atomic_path, write_atomically


def test_a_finished_file_has_the_umask_permissions_not_mkstemps_0600(tmp_path):
    current = os.umask(0)
    os.umask(current)
    write_atomically(tmp_path / "runs.csv", "a,b\n1,2\n")
    assert (tmp_path / "runs.csv").read_text() == "a,b\n1,2\n"
    # What open() would give (0644 under the usual umask 022); mkstemp alone gives 0600.
    assert stat.S_IMODE((tmp_path / "runs.csv").stat().st_mode) == 0o666 & ~current


def test_an_error_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "report.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            assert tmp.suffix == ".json" and tmp.parent == tmp_path
            raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]
