"""research/search_trial.py: the grid's settings reach the search as written."""

import pytest

from research import search_trial


def test_the_grid_reads_each_setting_as_h_beta_t_and_distance_cost(monkeypatch, capsys):
    seen = []

    def fake_evaluate(policy, env, maps, seed, batch_size):
        planner = policy.planner
        seen.append((planner.horizon, policy.weight, policy.temperature, planner.distance_cost))
        assert seed == search_trial.VALIDATION_SEED and maps == batch_size == 7
        return {"mean": 1.0, "std": 0.0, "returns": [1.0] * maps}

    monkeypatch.setattr(search_trial, "evaluate", fake_evaluate)
    monkeypatch.setattr(search_trial, "load_agent", lambda *a, **k: (None, None, None))
    search_trial.grid(7, 0, ["4:2:1:0.3", "3:0.5:0.7:0"])
    assert seen == [(4, 2.0, 1.0, 0.3), (3, 0.5, 0.7, 0.0)]
    assert "H=4 β=2 T=1 distance cost 0.3: 1.00" in capsys.readouterr().out


def test_a_bad_setting_is_refused():
    with pytest.raises(ValueError, match="H:β:T:dc"):
        search_trial.grid(7, 0, ["4:2"])


def test_beta_zero_is_the_ensemble_alone_and_outside_keeps_its_record(monkeypatch, tmp_path):
    import json

    seen = []

    def fake_evaluate(policy, env, maps, seed, **kw):
        seen.append((getattr(policy, "planner", None), seed))
        return {"mean": 2.0, "std": 0.0, "returns": [2.0] * maps}

    monkeypatch.setattr(search_trial, "evaluate", fake_evaluate)
    monkeypatch.setattr(search_trial, "load_agent", lambda *a, **k: (None, None, None))
    monkeypatch.setattr(search_trial, "COMMITTED", tmp_path)
    search_trial.grid(3, 0, ["4:0:1:0.3"], "dart_search_ensemble")
    assert seen == [(None, search_trial.VALIDATION_SEED)]  # no planner: the net's π alone
    search_trial.outside("dart_search_ensemble")
    assert [s for _, s in seen[1:]] == [12345] * 3
    record = tmp_path / "runs" / "dart_search_ensemble" / "seed2" / "eval_seed12345.json"
    assert json.loads(record.read_text())["mean"] == 2.0
