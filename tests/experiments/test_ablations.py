from dataclasses import asdict

import pytest

from rl_mapping.experiments.ablations import VARIANTS, finding, table_markdown, variant_app


def changed_keys(app) -> list[str]:
    base, other = asdict(variant_app("base", 1000, 0, "cpu")), asdict(app)
    return [f"{g}.{k}" for g in ("env", "train") for k in base[g] if base[g][k] != other[g][k]]


@pytest.mark.parametrize("name", [n for n in VARIANTS if n != "base"])
def test_each_variant_changes_one_key_of_the_base(name):
    (override,) = VARIANTS[name][1]  # one train.py override of the base recipe
    key = override.split("=")[0]
    app = variant_app(name, 1000, 2, "cpu")
    assert changed_keys(app) == [key] and app.seed == 2
    assert key in VARIANTS[name][0]  # the label names the key it changes


def test_the_base_is_the_lockstep_setting_with_the_papers_hyper_parameters():
    app = variant_app("base", 1000, 0, "cpu")
    assert app.train.num_envs == 16 and app.train.lr == 1e-4 and app.arch.name == "mlp"
    assert app.train.episodes == 1000 and app.train.n_steps == 20


def row(name, means):
    m = sum(means) / len(means)
    return {
        "variant": name,
        "change": VARIANTS[name][0],
        "seed_means": means,
        "seed_mean": m,
        "seed_std": 0.0,
        "seed_range": [min(means), max(means)],
        "vs_base": None,
        "updates": 940,
    }


def test_finding_needs_every_seed_beyond_every_seed_of_the_base():
    base = row("base", [100.0, 110.0, 120.0])
    assert finding(row("lr_x16", [121.0, 125.0, 130.0]), base) == "helps"
    assert finding(row("lr_x16", [90.0, 95.0, 99.0]), base) == "hurts"
    assert finding(row("lr_x16", [119.0, 125.0, 130.0]), base) == "within the seed spread"
    rows = [base, {**row("bootstrap", [121.0, 125.0, 130.0]), "vs_base": 15.33}]
    meta = {"episodes": 1000, "seeds": 3, "maps": 1000, "device": "cpu", "git": "abc"}
    text = table_markdown(
        {"meta": {**meta, "date": "d", "wall_seconds": 60, "myopic": 251.0}, "rows": rows}
    )
    assert "| bootstrap |" in text and "+15.3" in text and "helps" in text
