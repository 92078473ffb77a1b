"""rl_mapping/experiments/claims.py: the comparisons are the tables' own numbers."""

from rl_mapping.experiments import claims


def row(name, mean, lo, hi, signal="hand-made"):
    return {"approach": name, "mean": mean, "ci95": [lo, hi], "signal": signal}


def test_verdicts_by_confidence_interval():
    a, b = row("a", 10, 9, 11), row("b", 12, 11.5, 12.5)
    assert claims.verdict(b, a) == "beats" and claims.verdict(a, b) == "falls below"
    assert claims.verdict(a, row("c", 10.5, 10, 11)) == "ties"


def test_the_best_planner_never_reads_the_true_map():
    rows = [row("oracle_sweep", 99, 98, 100), row("sweep", 50, 49, 51), row("x", 1, 0, 2, "reward")]
    assert claims.best_planner(rows)["approach"] == "sweep"


def test_the_committed_pages_are_the_tables_rendering():
    assert (claims.RESULTS / "claims.md").read_text() == claims.markdown()
    assert (claims.RESULTS / "claims_short.md").read_text() == claims.short()
