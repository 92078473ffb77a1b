"""experiments/tables.py: any runs' eval.json as one page, grouped by training seed."""

from dataclasses import asdict

from rl_mapping.config import EnvConfig
from rl_mapping.experiments.tables import run_rows as rows


def test_report_groups_by_training_seed_and_labels_what_differs():
    def checkpoint_eval(train_seed, eval_seed, mean, **env):
        cfg = {**asdict(EnvConfig()), **env}
        return {
            "policy": "mlp (sampled)",
            "returns": [mean, mean],
            "mean": mean,
            "episodes": 2,
            "config": {"env": cfg, "eval": {"seed": eval_seed}, "policy": {"path": "x"}},
            "trained_config": {"seed": train_seed, "env": cfg, "train": {"episodes": 64}},
            "run_dir": f"r{train_seed}-{eval_seed}",
        }

    # four re-evaluations of one trained agent are one seed, not four
    one = rows([checkpoint_eval(0, s, 100.0 + s) for s in range(4)])
    assert len(one) == 1 and one[0]["seeds"] == 1 and one[0]["evaluations"] == 4
    assert one[0]["budget"] == "64 episodes" and one[0]["seed_std"] == 0.0
    two = rows([checkpoint_eval(0, 0, 100.0), checkpoint_eval(1, 0, 110.0)])
    assert two[0]["seeds"] == 2 and two[0]["seed_std"] == 5.0
    drones = rows([checkpoint_eval(0, 0, 100.0, num_agents=2)])
    assert drones[0]["approach"] == "mlp (sampled) (num_agents=2)"  # no LABELS entry: as is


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
    with pytest.raises(ValueError, match=r"\['approach', 'signal'\] first, then any of"):
        rows_markdown(rows, ["approach", "signal", "tset"])
