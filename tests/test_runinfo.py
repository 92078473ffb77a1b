"""rl_mapping/runinfo.py: the run lock leaves nothing behind, durations in a person's unit."""

import errno
import os
import stat

import pytest

from rl_mapping.config import ConfigError
from rl_mapping.runinfo import atomic_write_bytes, duration, run_lock


def test_the_run_lock_is_exclusive_and_leaves_no_file(tmp_path):
    with run_lock(tmp_path):
        assert (tmp_path / ".lock").is_file()
        with pytest.raises(ConfigError, match="in use by another run"):
            with run_lock(tmp_path):
                pass
    assert not (tmp_path / ".lock").exists()
    with pytest.raises(KeyboardInterrupt):  # a Ctrl-C leaves none either
        with run_lock(tmp_path):
            raise KeyboardInterrupt
    assert not (tmp_path / ".lock").exists()


def test_durations_in_the_unit_a_person_reads():
    assert [duration(s) for s in (42, 150, 3 * 3600, 3 * 86400)] == [
        "42 s",
        "2.5 min",
        "3.0 h",
        "3.0 days",
    ]


def test_atomic_writes_clean_up_after_a_killed_writer_and_keep_the_usual_mode(tmp_path):
    target = tmp_path / "file.json"
    stale = tmp_path / ".file.json.abc123.tmp"
    stale.write_bytes(b"half")
    atomic_write_bytes(target, b"{}")
    assert not stale.exists() and target.read_bytes() == b"{}"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o644 & ~mask


def test_a_full_disk_names_the_file_it_was_writing(tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as err:
        atomic_write_bytes(tmp_path / "eval.json", b"{}")
    assert err.value.filename == str(tmp_path / "eval.json")
    assert not list(tmp_path.iterdir())  # no temp file left
