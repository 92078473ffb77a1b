"""make verify: fresh returns compared map for map with the committed ones."""

import json

import pytest

from rl_mapping.config import EnvConfig
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.run import verify


def write_results(folder, learned: bool):
    """A results dir whose table has the random policy (and the shipped MLP seeds)."""
    returns = evaluate(make_policy("random"), EnvConfig(), 4)
    record = {"returns": returns["returns"], "seconds": 5000.0}  # 20 s for 4 maps
    (folder / "returns.json").write_text(json.dumps({"returns": {"random": record}}))
    rows = [{"approach": "random"}, {"approach": "resnet", "not_run": True}]
    rows += [{"approach": "mlp"}] if learned else []
    (folder / "table.json").write_text(json.dumps({"rows": rows}))
    (folder / "table.md").write_text("| the committed table |\n")


@pytest.fixture
def results(tmp_path, monkeypatch):
    write_results(tmp_path, learned=False)
    monkeypatch.setattr(verify, "RESULTS", tmp_path)
    return tmp_path


def test_every_approach_of_the_table_is_checked(tmp_path):
    write_results(tmp_path, learned=True)
    labels = [c.label for c in verify.checks(tmp_path)]
    assert labels[0] == "random" and all("mlp seed" in x for x in labels[1:]) and len(labels) == 4


def test_matching_returns_pass_and_a_changed_one_fails(results, capsys):
    assert verify.main(["--maps", "4"]) == 0
    out = capsys.readouterr().out
    assert "matches map for map" in out and "the committed table" in out and "estimate" in out
    data = json.loads((results / "returns.json").read_text())
    data["returns"]["random"]["returns"][2] += 0.5
    (results / "returns.json").write_text(json.dumps(data))
    assert verify.main(["--maps", "4"]) == 1
    assert "DIFFERS (max Δ 0.5000)" in capsys.readouterr().out


def test_a_shipped_agent_reproduces_its_committed_returns():
    check = verify.agent_check(verify.MODELS / "mlp" / "seed0")
    fresh = evaluate(check.policy(), check.env, 8)
    assert verify.compare(fresh["returns"], check.committed) <= verify.TOLERANCE


def test_maps_out_of_range_are_refused():
    with pytest.raises(SystemExit) as stop:
        verify.main(["--maps", "0"])
    assert stop.value.code == 2


def test_the_estimate_is_the_recorded_rest_at_this_machines_pace():
    pace = verify.Pace(recorded_total=100.0)
    assert pace.factor == 1.0 and pace.left() == 100.0
    pace.add(recorded=10.0, took=20.0)  # twice as slow as the table's machine
    assert pace.factor == 2.0 and pace.left() == 180.0
    pace.add(recorded=90.0, took=90.0)
    assert pace.left() == 0.0


def test_a_check_in_chunks_gives_the_returns_of_one_run(results):
    check = verify.checks(results)[0]
    whole = evaluate(check.policy(), check.env, 4)["returns"]
    verify.CHUNK, chunk = 3, verify.CHUNK
    try:
        from tqdm import tqdm

        with tqdm(total=4, disable=True) as bar:
            first = verify.run_check(check, 1, verify.Pace(1.0), bar)
            rest = verify.run_check(check, 4, verify.Pace(1.0), bar, first=1, returns=first)
    finally:
        verify.CHUNK = chunk
    assert rest == whole


def test_a_nan_or_a_missing_return_is_a_difference_never_a_match(results, capsys):
    assert verify.compare([1.0, 2.0], [1.0, 2.0]) == 0.0
    assert verify.compare([1.0, float("nan")], [1.0, 2.0]) == float("inf")
    assert verify.compare([1.0, 2.0], [1.0, None]) == float("inf")
    assert verify.compare([1.0, 2.0], [1.0]) == float("inf")  # fewer committed maps
    record = json.loads((results / "returns.json").read_text())
    record["returns"]["random"]["returns"][1] = float("nan")
    (results / "returns.json").write_text(json.dumps(record))
    assert verify.main(["--maps", "4"]) == 1
    assert "FAILED" in capsys.readouterr().out


def test_a_corrupt_or_missing_record_is_one_line_naming_the_file(results):
    from rl_mapping.config import ConfigError

    (results / "returns.json").write_text("{not json")
    with pytest.raises(ConfigError, match="returns.json: not valid JSON"):
        verify.checks(results)
    (results / "returns.json").write_text(json.dumps({"seed": 0}))
    with pytest.raises(ConfigError, match="not a returns.json"):
        verify.checks(results)
    write_results(results, learned=True)
    with pytest.raises(ConfigError, match="eval.json: no such file"):
        verify.checks(results, models=results / "no_models")
