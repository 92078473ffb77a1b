"""experiments/beyond_runs.py: where each beyond row keeps its records, and the searches its
search rows act with (conf/table/beyond.yaml)."""

from rl_mapping.experiments.beyond_runs import ROWS, SEARCH, SEARCHES, TIMED, records_of


def test_a_row_keeps_its_records_under_its_name_unless_the_spec_says():
    assert records_of("dart") == "dart"
    assert records_of("dagger_two_channels") == "two_channels"
    assert records_of("dagger_ppo") == "ppo"
    assert all(records_of(name) == row.get("records", name) for name, row in ROWS.items())


def test_the_search_rows_act_with_the_plain_and_the_timed_search():
    assert list(SEARCHES) == [n for n, row in ROWS.items() if "search" in row]
    assert SEARCHES["dart_ensemble_search"] is SEARCH
    assert SEARCHES["dart_ensemble_timed_search"] is TIMED
    assert TIMED.search_weight_final > TIMED.search_weight  # greedier late, not early
