"""experiments/__main__.py: the table command's flags, and the ones a profile would ignore
refused in one line (`make reproduce-table` runs it; the profiles' own runs are in their tests)."""

import sys

import pytest


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--profile", "rl", "--maze", "1"], "MAZE=1 with PROFILE=rl is not allowed"),
        (["--profile", "rl", "--train-only", "mlp"], "--train-only mlp with --profile rl"),
    ],
)
def test_flags_a_profile_would_ignore_are_refused(monkeypatch, argv, message):
    from rl_mapping.experiments import __main__ as command

    monkeypatch.setattr(sys, "argv", ["reproduce", *argv])
    with pytest.raises(SystemExit, match=message):
        command.parse_args()


@pytest.mark.parametrize("flag", ["--train", "--maze", "--ship"])
def test_reproduce_takes_only_zero_or_one_for_its_switches(flag, capsys, monkeypatch):
    from rl_mapping.experiments import __main__ as command

    monkeypatch.setattr(sys, "argv", ["reproduce", flag, "7"])
    with pytest.raises(SystemExit) as stop:
        command.parse_args()
    assert stop.value.code == 2 and "invalid choice" in capsys.readouterr().err
