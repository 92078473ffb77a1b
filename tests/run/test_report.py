"""run/report.py: any runs' eval.json as one page, grouped by training seed."""

from dataclasses import asdict

from rl_mapping.config import EnvConfig
from rl_mapping.run.report import run_rows as rows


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


def test_the_page_lists_each_group_and_an_empty_folder_is_refused(tmp_path, capsys):
    import json

    import pytest

    from rl_mapping.run.report import main

    for seed, mean in ((0, 100.0), (1, 110.0)):
        run = tmp_path / f"run{seed}"
        run.mkdir()
        config = {"seed": seed, "env": asdict(EnvConfig())}
        record = {"policy": "mlp", "returns": [mean] * 2, "mean": mean, "episodes": 2}
        record |= {"config": config, "episodes_trained": 64, "last100_mean": mean - 1}
        (run / "eval.json").write_text(json.dumps(record))
    main([str(tmp_path), "--out", str(tmp_path / "page.md")])
    page = (tmp_path / "page.md").read_text()
    assert page == capsys.readouterr().out.removesuffix("\n")
    assert "| MLP | 105.00 ± 5.00 |" in page and "| 105.00 ± 5.00 (2 seeds) | 104.00 |" in page
    assert page.splitlines()[-1].endswith("| 64 episodes |")
    with pytest.raises(SystemExit, match="no eval.json under"):
        main([str(tmp_path / "run0" / "nothing")])
