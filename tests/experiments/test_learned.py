"""experiments/learned.py (PROFILE=rl and PROFILE=settings, one runner for both specs): each
recipe is its experiment file, every row's figures its runs' own on two map sets kept apart,
and a planner that cannot run in a setting says why in its row."""

import json
from argparse import Namespace
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest

from rl_mapping.config import ConfigError
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments import learned
from rl_mapping.experiments.study import TEST_SEED
from rl_mapping.run.recipes import names, recipe, table

TINY = (
    "env.size=6",
    "env.episode_length=20",
    "train.num_envs=4",
    "train.episodes=8",
    "train.n_steps=5",
    "train.eval_every=4",
    "train.eval_maps=3",
    "train.eval_episodes=4",
    "train.checkpoint_every=4",
    "train.progress=false",
)
LEVERS = table("rl")["levers"]


def test_recipe_is_the_experiment_file():
    app = recipe("ppo_reward", "seed=2")
    assert app.seed == 2 and app.algo.name == "ppo" and app.arch.name == "egocentric"
    assert app.env.visited_channel and app.train.bootstrap_at_time_limit
    assert app.train.eval_seed != TEST_SEED  # choices read off validation maps
    assert "ppo_reward" in names()
    with pytest.raises(ConfigError, match="experiment='nope'"):
        recipe("nope")


@pytest.mark.parametrize("lever", sorted(LEVERS))
def test_every_lever_changes_only_the_keys_it_names(lever):
    """A lever changes only what it names: its run is the recipe's with its overrides."""
    base = asdict(recipe("ppo_reward", "seed=1"))
    changed = asdict(recipe("ppo_reward", "seed=1", *LEVERS[lever]))
    named = {o.split("=")[0] for o in LEVERS[lever]}
    differ = {
        f"{group}.{key}"
        for group in ("env", "arch", "algo", "train")
        for key in base[group]
        if base[group][key] != changed[group][key]
    }
    assert differ and differ <= named


def test_each_spec_is_settings_of_recipes_with_their_records_folders():
    rl, settings = learned.studies("rl"), learned.studies("settings")
    assert list(rl) == ["paper"] and list(settings) == ["maze", "range", "drones2", "drones4"]
    (head, *_, first) = rl["paper"]
    assert head.committed == (learned.RESULTS / "rl" / head.recipe).resolve()
    assert first.recipe == "ppo_reward" and first.committed == (learned.RESULTS / "rl").resolve()
    assert head.marks == {"myopic": 251.15, "frontier": 317.06, "sweep_carry_on": 336.53}
    maze, older = settings["maze"][:2]
    assert maze.committed == (learned.RESULTS / "settings" / "maze" / maze.recipe).resolve()
    assert maze.marks == {} and maze.setting == "maze"
    assert maze.temperatures == (0.3,) and older.temperatures == (0.6,)  # its own, the table's


def test_the_headlines_are_what_train_rl_and_train_settings_train(capsys):
    assert learned.headlines("rl") == [learned.studies("rl")["paper"][0].recipe]
    assert learned.headlines("settings", ["drones2"]) == ["ppo_drones2_endgame"]
    with pytest.raises(SystemExit, match=r"\['moon'\] are not in settings: one of"):
        learned.headlines("settings", ["moon"])
    learned.cli(["--headlines", "settings", "maze", "range"])  # the Makefile's command
    assert capsys.readouterr().out.split() == ["ppo_maze_prior_k3", "ppo_range_v2"]


def test_marks_are_the_settings_own_planners_unless_the_spec_gives_them():
    planners = [
        {"approach": "oracle_sweep", "signal": "hand-made", "mean": 9.0, "validation_mean": 9.0},
        {"approach": "myopic", "signal": "hand-made", "mean": 2.0, "validation_mean": 2.5},
        {"approach": "frontier", "signal": "hand-made", "mean": 3.0, "validation_mean": 3.5},
        {"approach": "sweep", "signal": "hand-made", "cannot_run": "local sensor only"},
    ]
    study = learned.with_marks(learned.studies("settings")["range"][0], planners)
    assert study.marks == {"myopic": 2.5, "frontier": 3.5}  # the oracle is not a mark
    paper = learned.studies("rl")["paper"][0]
    assert learned.with_marks(paper, planners).marks == paper.marks


def test_each_setting_round_two_recipe_is_the_round_two_recipe_moved_into_its_setting():
    """ppo_maze_v2 / ppo_range_v2 / ppo_drones2 are conf/experiment/ppo_reward_v2.yaml with the
    setting's env (and its own length); each heads its setting but the maze, where its planner-
    prior recipe (below) does."""
    base = recipe("ppo_reward_v2")
    maze, ranged, team = recipe("ppo_maze_v2"), recipe("ppo_range_v2"), recipe("ppo_drones2")
    assert maze.env == replace(base.env, map="prims")
    assert ranged.env == replace(base.env, sensor="range", num_actions=6)
    assert team.env == replace(base.env, num_agents=2)
    for app in (maze, ranged, team):
        assert app.algo == base.algo and app.arch == base.arch
        assert replace(app.train, episodes=base.train.episodes) == base.train


def test_the_maze_headline_is_its_pilot_made_a_recipe():
    """conf/experiment/ppo_maze_prior_k3.yaml is the pilot research/prior_trial.py trained
    (ppo_maze_prior at κ = 3 for 5,120 episodes), so its seed 0 is that pilot's run."""
    pilot = recipe("ppo_maze_prior", "algo.prior_weight=3", "train.episodes=5120")
    assert recipe("ppo_maze_prior_k3") == pilot
    assert pilot.algo.prior == "frontier" and pilot.env.map == "prims"


def only(spec_name: str, recipes: dict, monkeypatch) -> None:
    """Table `spec_name` with each setting's recipes replaced by `recipes` (the tests' own)."""
    spec = table(spec_name)
    settings = {name: {**entry, "recipes": recipes} for name, entry in spec["settings"].items()}
    patched = {**spec, "settings": settings}
    monkeypatch.setattr(learned, "table", lambda name: patched if name == spec_name else spec)


@pytest.mark.slow
def test_rl_rows_are_the_runs_own_on_two_map_sets(tmp_path, monkeypatch):
    args = Namespace(train=1, seeds=2, out=str(tmp_path / "results"), root=str(tmp_path / "o"))
    only("rl", {"ppo_reward": {"label": "tiny (ours)", "records": "."}}, monkeypatch)
    monkeypatch.setattr(learned, "planners_for", lambda s: {"myopic": PolicyConfig(name="myopic")})
    learned.main("rl", args, "cpu", overrides=TINY, maps=5)
    table_json = json.loads((tmp_path / "results" / "table.json").read_text())
    rows = {r["approach"]: r for r in table_json["rows"]}
    learned_row, greedy, myopic = rows["ppo_reward"], rows["ppo_reward_greedy"], rows["myopic"]
    first, second = table_json["rows"][:2]
    assert first.get("selected") and not second.get("selected")
    assert first["validation_mean"] >= second["validation_mean"]
    assert learned_row["signal"] == "reward" and learned_row["seeds"] == 2
    assert learned_row["maps"] == 5
    assert learned_row["selected_on"] == table_json["meta"]["validation_seed"] != 0
    dirs = learned_row["run_dirs"]
    tests = [json.loads(open(f"{d}/eval_test.json").read()) for d in dirs]
    assert learned_row["mean"] == pytest.approx(np.mean([t["returns"] for t in tests]))
    valid = [json.loads(open(f"{d}/eval.json").read()) for d in dirs]
    assert all(v["eval_seed"] == learned_row["selected_on"] for v in valid)
    assert learned_row["validation_mean"] == pytest.approx(np.mean([v["mean"] for v in valid]))
    assert valid[0]["returns"] != tests[0]["returns"]  # other maps
    assert len(valid[0]["evals"]) == 2
    greedy_valid = [json.loads(open(f"{d}/eval_validation_greedy.json").read()) for d in dirs]
    assert greedy["validation_mean"] == pytest.approx(np.mean([v["mean"] for v in greedy_valid]))
    # Of the sampling temperatures only the best on the validation maps is read on the test maps
    temperatures = table("rl")["temperatures"]
    options = first["acting_validation"]
    best = max(temperatures, key=lambda t: np.mean(options[f"sampled at T={t:g}"]))
    cooled = rows[f"ppo_reward_t{best:g}"]
    assert cooled["temperature"] == best and f"policy.temperature={best:g}" in cooled["evaluate"]
    for d in dirs:
        assert [p.name for p in Path(d).glob("eval_test_t*.json")] == [f"eval_test_t{best:g}.json"]
        assert len(list(Path(d).glob("eval_validation_t*.json"))) == len(temperatures)
    out = tmp_path / "results"
    assert "how the agent acts" in (out / "levers.md").read_text()
    assert (out / "runs" / "seed0" / "eval.json").is_file()  # records: folder . and records .
    assert myopic["validation_mean"] != myopic["mean"]
    end = table_json["meta"]["settings"]["paper"]["end_game"]  # agent and planner, same maps
    assert end["planner"] == "myopic" and end["eval_seed"] == learned_row["selected_on"]
    assert [len(c) for c in end["removed"].values()] == [21, 21]  # T + 1 = 21 steps of TINY
    assert all(c[0] == 0 for c in end["removed"].values())
    for name in ("table.md", "levers.md", "learning_curves.png", "rollout.gif", "end_game.png"):
        assert (out / name).stat().st_size > 0
    page = (out / "table.md").read_text()
    assert "validation" in page and "Ceiling" in page and "### paper:" in page


@pytest.mark.slow
def test_settings_rows_per_setting_with_refusals_as_rows(tmp_path, monkeypatch):
    planners = {
        "myopic": PolicyConfig(name="myopic"),
        "sweep": PolicyConfig(name="sweep"),
        "infogain": PolicyConfig(name="infogain"),
    }
    monkeypatch.setattr(learned, "planners_for", lambda setting: planners)
    args = Namespace(train=1, seeds=1, out=str(tmp_path / "r"), root=str(tmp_path / "o"))
    small_levels = ("env.levels='5x1,3x3'", "algo.minibatches=2")  # round two, 6×6 world
    learned.main("settings", args, "cpu", overrides=TINY + small_levels, maps=4)
    table_json = json.loads((tmp_path / "r" / "table.json").read_text())
    by = {(r["setting"], r["approach"]): r for r in table_json["rows"]}
    assert "env.sensor=local" in by["range", "infogain"]["cannot_run"]
    assert "mean" in by["maze", "sweep"] and "mean" in by["range", "sweep"]  # the fan sweep
    for name, (head, *_) in learned.studies("settings").items():
        rows = [r for r in table_json["rows"] if r["setting"] == name]
        assert rows[0]["selected"] and rows[0]["maps"] == 4
        assert rows[0]["signal"] == ("reward+prior" if name in ("maze", "drones2") else "reward")
        assert rows[0]["selected_on"] == table_json["meta"]["validation_seed"] != 0
        for figure in (f"learning_curves_{name}.png", f"rollout_{name}.gif", f"levers_{name}.md"):
            assert (tmp_path / "r" / figure).stat().st_size > 0
        records = tmp_path / "r" / name / head.recipe / "runs"
        assert (records / "seed0" / "eval.json").is_file()  # the headline's, in its folder
    assert "end_game" not in table_json["meta"]["settings"]["maze"]
    assert "cannot run" in (tmp_path / "r" / "table.md").read_text()


def test_the_averaging_options_line_reads_its_record(tmp_path):
    assert learned.averaging_line(tmp_path / "none.json") == []
    record = {"maps": 1000, "seed_means": {"final weights": [1.0, 2.0], "last 2": [3.0, 5.0]}}
    (tmp_path / "a.json").write_text(json.dumps(record))
    (line,) = learned.averaging_line(tmp_path / "a.json")
    assert "1000 maps" in line and "final weights 1.00 / 2.00 (mean 1.50)" in line
    assert "last 2 3.00 / 5.00 (mean 4.00)" in line
    lever = learned.averaging_line(tmp_path / "a.json", "envs32")[0]
    assert "runs of lever envs32, 1000 maps" in lever


def test_a_finished_lever_line_gives_its_final_agent_beside_the_recipe(tmp_path):
    folder = tmp_path / "lr3e-4" / "seed1"
    folder.mkdir(parents=True)
    curve = {"evals": [{"episode": 640, "return": 250.0}]}
    (folder / "train_returns.json").write_text(json.dumps(curve))
    runs = [{"config": {"seed": 1}, "evals": [{"episode": 640, "return": 260.0}], "mean": 316.5}]
    (line,) = learned.lever_lines(runs, tmp_path, LEVERS)[:1]
    assert line.startswith("- `train.num_envs=32 algo.minibatches=4 train.lr=3e-4`, seed 1")
    assert "640: 250.0 (260.0)" in line and "final" not in line  # stopped early
    final = {"mean": 317.25, "episodes": 1000, "train_seconds": 2400.4}
    (folder / "eval.json").write_text(json.dumps(final))
    (line,) = learned.lever_lines(runs, tmp_path, LEVERS)[:1]
    assert "final agent 317.25 on 1000 maps (recipe 316.50), trained in 2400 s" in line


def test_a_new_learned_table_is_one_yaml_file(tmp_path, monkeypatch):
    """Any conf/table/<name>.yaml of settings with recipes is a learned table (and so a
    PROFILE of make reproduce-table); a spec of settings without recipes (tuning's) is not."""
    from rl_mapping.run import recipes

    (tmp_path / "table").mkdir()
    own = {"ppo_reward": {"label": "l"}, "ppo_reward_v2": {"label": "m", "temperatures": [0.3]}}
    mine = {"settings": {"paper": {"description": "d", "recipes": own}}, "temperatures": [0.6]}
    (tmp_path / "table" / "mine.yaml").write_text(json.dumps(mine))  # JSON is YAML
    (tmp_path / "table" / "grids.yaml").write_text(json.dumps({"settings": {"paper": {}}}))
    monkeypatch.setattr(recipes, "CONF", tmp_path)
    recipes.table.cache_clear()
    try:
        assert recipes.learned_tables() == ["mine"]
        studies = learned.studies("mine")["paper"]
        assert [s.recipe for s in studies] == ["ppo_reward", "ppo_reward_v2"]
        assert [s.temperatures for s in studies] == [(0.6,), (0.3,)]  # the table's, or its own
    finally:
        recipes.table.cache_clear()
    assert learned.TABLES == ["rl", "settings"]


def test_a_table_whose_rows_were_re_made_since_says_which_when_and_why():
    """A setting's rows re-made after the table (the others kept as made) name themselves in
    the page's first paragraph, with the commit and date they were re-made at."""
    record = json.loads((Path(learned.RESULTS) / "settings" / "table.json").read_text())
    meta = {k: v for k, v in record["meta"].items() if k != "remade"}
    plain = learned.table_markdown({**record, "meta": meta}).splitlines()[0]
    assert "Re-made since" not in plain
    remade = {"rows": "the maze rows", "why": "timed alone", "git": "0123456789abcdef", "date": "d"}
    first = learned.table_markdown({**record, "meta": {**meta, "remade": remade}}).splitlines()[0]
    assert first == plain + " Re-made since: the maze rows (timed alone; git 0123456789ab, d)."
    later = {**remade, "rows": "the range planners", "why": "re-tuned"}
    both = {**meta, "remade": [remade, later]}
    first = learned.table_markdown({**record, "meta": both}).splitlines()[0]
    assert first.endswith(
        "(timed alone; git 0123456789ab, d); the range planners (re-tuned; git 0123456789ab, d)."
    )
