"""rl_mapping/runinfo.py: the run lock leaves nothing behind, durations in a person's unit."""

import pytest

from rl_mapping.config import ConfigError
from rl_mapping.runinfo import duration, run_lock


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
