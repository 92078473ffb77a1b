"""experiments/tables.py: the learned tables' columns, chosen by a spec."""


def test_a_tables_spec_chooses_its_learned_columns_and_a_bad_one_is_refused():
    import pytest

    from rl_mapping.experiments.tables import rows_markdown

    rows = [
        {"label": "agent", "signal": "reward", "mean": 1.5, "std": 0.25, "p10": 1.0},
        {"label": "sweep", "signal": "hand-made", "cannot_run": "local sensor only"},
    ]
    lines = rows_markdown(rows, ["approach", "signal", "test", "p10"])
    assert lines == [
        "| Approach | signal | test: mean ± std | 10th pct |",
        "|---|---|---:|---:|",
        "| agent | reward | 1.50 ± 0.25 | 1.0 |",
        "| sweep | hand-made | cannot run: local sensor only |",
    ]
    assert rows_markdown(rows[1:])[-1].endswith("cannot run: local sensor only |||||||")
    left_out = {"label": "h4", "signal": "hand-made", "cannot_run": "too slow", "left_out": True}
    assert rows_markdown([left_out], ["approach", "signal", "test"])[-1] == (
        "| h4 | hand-made | not run here: too slow |"
    )
    with pytest.raises(ValueError, match=r"\['approach', 'signal'\] first, then any of"):
        rows_markdown(rows, ["approach", "signal", "tset"])
