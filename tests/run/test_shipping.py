"""The trained agents shipped in models/ load and run (TRAIN=0 of make reproduce-table); how
runs' records are kept beside the tables (shipping.keep_run_records)."""

from pathlib import Path

import pytest

from rl_mapping.config import EnvConfig
from rl_mapping.experiments.learned import studies
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate

MODELS = Path(__file__).resolve().parents[2] / "models"


def shipped(arch: str) -> list[Path]:
    """The folders TRAIN=0 evaluates for `arch`: one per training seed, or one."""
    return sorted((MODELS / arch).glob("seed*")) or [MODELS / arch]


@pytest.mark.parametrize("arch", ["mlp", pytest.param("cnn", marks=pytest.mark.slow)])
def test_shipped_checkpoints_evaluate_and_reproduce_their_runs(arch):
    """Every shipped seed loads and runs, far above random; one shipped with its run's
    eval.json gives, map for map, the returns that run recorded (its first 10 held-out maps)."""
    import json

    for folder in shipped(arch):
        net, app, file = load_agent(str(folder), EnvConfig(), "cpu")
        assert app.arch.name == arch and app.train.episodes == 10_000
        result = evaluate(agent_policy(net), EnvConfig(), episodes=10, batch_size=10)
        assert result["mean"] > 120  # a trained agent, far above random (92 on average)
        record = folder / "eval.json"
        if record.is_file():
            recorded = json.loads(record.read_text())["returns"][:10]
            assert result["returns"] == pytest.approx(recorded, abs=1e-4), folder


@pytest.mark.slow  # six agents; the fast suite keeps one shipped MLP and one reward agent
@pytest.mark.parametrize(("name", "seed"), [(n, s) for n in ("dart", "dagger") for s in (0, 1, 2)])
def test_shipped_beyond_agents_reproduce_their_rows(name, seed):
    """models/<dart|dagger>/seed<s> gives, map for map, the returns its run recorded (the
    first 20 of the 1000 held-out maps behind results/beyond/table.json, TRAIN=0's rows)."""
    import json

    from rl_mapping.experiments import beyond
    from rl_mapping.run.recipes import recipe

    env = beyond.env_of(name)
    net, app, _ = load_agent(str(MODELS / name / f"seed{seed}"), env, "cpu")
    assert app.algo.name == "dagger" and app.arch.name == "egocentric" and app.seed == seed
    assert app.algo == recipe(beyond.ROWS[name].get("recipe", beyond.SPEC["recipe"])).algo
    runs = MODELS.parent / "results" / "beyond" / "runs" / name
    result = evaluate(agent_policy(net), env, episodes=20, batch_size=20)
    for record in (runs / f"seed{seed}" / "eval.json", MODELS / name / f"seed{seed}" / "eval.json"):
        recorded = json.loads(record.read_text())
        assert result["returns"] == pytest.approx(recorded["returns"][:20], abs=1e-4), record


@pytest.mark.slow  # 6 ensembles of 3-5 members: the fast suite keeps the single agents
@pytest.mark.parametrize(("K", "seed"), [(k, s) for k in (5, 3) for s in (0, 1, 2)])
def test_shipped_ensembles_name_their_students_and_reproduce_their_row(K, seed):
    """models/dart_ensemble*/seed<e> is students eK … eK + K − 1 of models/dart/ acting as
    one: map for map the returns behind its table row (its first 10 held-out maps)."""
    import json

    from rl_mapping.experiments import beyond
    from rl_mapping.learners.nets import Ensemble

    folders = {size: name for name, size in beyond.ENSEMBLES.items()}
    assert set(folders) == {5, 3} and beyond.ENSEMBLE == 5
    folder = MODELS / folders[K] / f"seed{seed}"
    net, _, _ = load_agent(str(folder), beyond.RECIPE.env, "cpu")
    assert isinstance(net, Ensemble) and len(net.members) == K
    recorded = json.loads((folder / "eval.json").read_text())
    assert recorded["members"] == list(range(seed * K, (seed + 1) * K))
    members = json.loads((folder / "ensemble.json").read_text())["members"]
    assert [(folder / m).resolve() for m in members] == [
        (MODELS / "dart" / f"seed{s}").resolve() for s in recorded["members"]
    ]
    result = evaluate(agent_policy(net), beyond.RECIPE.env, episodes=10, batch_size=10)
    assert result["returns"] == pytest.approx(recorded["returns"][:10], abs=1e-4)


@pytest.mark.slow  # a horizon-4 search each step: ~1 min a seed and row
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("row", ["dart_ensemble_search", "dart_ensemble_timed_search"])
def test_the_search_rows_reproduce_their_records(seed, row):
    """models/dart_ensemble/seed<e> acting with beyond.SEARCHES[row] gives, map for map, the
    first 10 returns of the test and validation records behind that row, and those records
    were made with that search and those students."""
    import json

    import torch

    from rl_mapping.eval_config import search_settings
    from rl_mapping.experiments import beyond
    from rl_mapping.learners.acting import Searched

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as the records were made: a sampled map can hinge on a near-tie
    try:
        folder = MODELS / "dart_ensemble" / f"seed{seed}"
        net, _, _ = load_agent(str(folder), beyond.RECIPE.env, "cpu")
        records = MODELS.parent / "results" / "beyond" / "runs" / beyond.records_of(row)
        members = json.loads((folder / "eval.json").read_text())["members"]
        search = beyond.SEARCHES[row]
        for eval_seed, name in ((0, "eval.json"), (beyond.VALIDATION_SEED, "eval_validation.json")):
            recorded = json.loads((records / f"seed{seed}" / name).read_text())
            assert recorded["members"] == members and recorded["seed"] == eval_seed
            assert recorded["search"] == search_settings(search)
            result = evaluate(Searched.from_config(net, search), beyond.RECIPE.env, 10, eval_seed)
            assert result["returns"] == pytest.approx(recorded["returns"][:10], abs=1e-4)
    finally:
        torch.set_num_threads(threads)


@pytest.mark.slow  # 3 ensembles of 5
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_expert_iteration_ensembles_name_their_students_and_teachers_and_reproduce(seed):
    """models/dart_search_ensemble/seed<e> is students 5e … 5e + 4 of models/dart_search/, each
    fine-tuned by conf/experiment/dart_search.yaml from models/dart/seed<s> towards
    models/dart_ensemble/seed<e> searching; acting as one, they give map for map the returns
    behind the row (its first 10 test maps) and their validation record's."""
    import json
    from dataclasses import replace

    from rl_mapping.experiments import beyond
    from rl_mapping.learners.nets import Ensemble
    from rl_mapping.run.recipes import recipe

    folder = MODELS / "dart_search_ensemble" / f"seed{seed}"
    net, _, _ = load_agent(str(folder), beyond.RECIPE.env, "cpu")
    assert isinstance(net, Ensemble) and len(net.members) == beyond.ENSEMBLE
    recorded = json.loads((folder / "eval.json").read_text())
    assert recorded["members"] == list(range(seed * 5, seed * 5 + 5))
    expert = recipe(beyond.ROWS["dart_search_ensemble"]["recipe"])
    for s in recorded["members"]:
        _, app, _ = load_agent(str(MODELS / "dart_search" / f"seed{s}"), beyond.RECIPE.env, "cpu")
        wanted = replace(
            expert.algo,
            init=f"models/dart/seed{s}",
            teacher_path=f"models/dart_ensemble/seed{seed}",
        )
        assert app.seed == s and app.algo == wanted and app.env == beyond.RECIPE.env
    records = MODELS.parent / "results" / "beyond" / "runs" / "dart_search_ensemble"
    for eval_seed, name in ((0, "eval.json"), (beyond.VALIDATION_SEED, "eval_validation.json")):
        recorded = json.loads((records / f"seed{seed}" / name).read_text())
        result = evaluate(agent_policy(net), beyond.RECIPE.env, 10, eval_seed, batch_size=10)
        assert result["returns"] == pytest.approx(recorded["returns"][:10], abs=1e-4), name


@pytest.fixture
def one_thread():
    """One intra-op thread: a sampled agent's map can hinge on a near-tie of two actions, and
    two threads split a matmul's sums differently (seed 1's validation map 11 flips)."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


# Every recipe of the rl table (conf/table/rl.yaml) → the folder its runs' records are kept in
REWARD_RECIPES = {study.recipe: study.committed / "runs" for study in studies("rl")["paper"]}


HEADLINE = studies("rl")["paper"][0].recipe  # the fast suite's; test-all checks every one


@pytest.mark.parametrize(
    ("name", "seed"),
    [
        pytest.param(r, n, marks=() if (r, n) == (HEADLINE, 0) else pytest.mark.slow)
        for r in sorted(REWARD_RECIPES)
        for n in (0, 1, 2)
    ],
)
def test_shipped_reward_agents_reproduce_their_test_and_validation_maps(name, seed, one_thread):
    """models/<recipe>/seed<s> (PROFILE=rl) gives, map for map, the returns recorded when
    its row was made: the first 20 test maps (eval.seed 0) and validation maps."""
    import json

    from rl_mapping.run.recipes import recipe

    app = recipe(name, f"seed={seed}")
    net, trained, _ = load_agent(str(MODELS / name / f"seed{seed}"), app.env, "cpu")
    assert trained.algo == app.algo and trained.arch == app.arch and trained.seed == seed
    results = MODELS.parent / "results" / "rl"
    records = REWARD_RECIPES[name] / f"seed{seed}"
    checks = [("eval_test.json", 0, 1.0), ("eval.json", app.train.eval_seed, 1.0)]
    # the table's row at a sampling temperature, when it has one: that is how its agent acts
    for row in json.loads((results / "table.json").read_text())["rows"]:
        if row["approach"].startswith(f"{name}_t") and row.get("temperature") not in (0, 1):
            checks.append((f"eval_test_t{row['temperature']:g}.json", 0, row["temperature"]))
    for file, map_seed, t in checks:
        policy = agent_policy(net, temperature=t)
        result = evaluate(policy, app.env, episodes=20, seed=map_seed, batch_size=20)
        recorded = json.loads((records / file).read_text())["returns"][:20]
        assert result["returns"] == pytest.approx(recorded, abs=1e-4), file


@pytest.mark.slow  # three nets a step; the shipped seeds (averaged) are checked above
def test_the_shipped_reward_ensemble_reproduces_its_records():
    """models/ppo_reward_ensemble (the three PPO seeds' final nets acting as one,
    results/rl/README.md) gives, map for map, its recorded returns on the first 10 test and
    validation maps."""
    import json

    from rl_mapping.run.recipes import recipe

    app = recipe("ppo_reward")
    net, _, _ = load_agent(str(MODELS / "ppo_reward_ensemble"), app.env, "cpu")
    records = MODELS.parent / "results" / "rl" / "ensemble"
    for file, map_seed in (("eval_test.json", 0), ("eval_validation.json", app.train.eval_seed)):
        result = evaluate(agent_policy(net), app.env, episodes=10, seed=map_seed, batch_size=10)
        recorded = json.loads((records / file).read_text())["returns"][:10]
        assert result["returns"] == pytest.approx(recorded, abs=1e-4), file


SETTING_RECIPES = {  # the shipped ones: recipe → (setting, its records under results/settings/)
    "ppo_maze": ("maze", "maze/runs"),
    "ppo_range": ("range", "range/runs"),
    "ppo_maze_v2": ("maze", "maze/ppo_maze_v2/runs"),
    "ppo_range_v2": ("range", "range/ppo_range_v2/runs"),
    "ppo_drones2": ("drones2", "drones2/ppo_drones2/runs"),
    "ppo_maze_prior_k3": ("maze", "maze/ppo_maze_prior_k3/runs"),
    "ppo_drones2_endgame": ("drones2", "drones2/ppo_drones2_endgame/runs"),
    "ppo_drones4": ("drones4", "drones4/ppo_drones4/runs"),
}
SETTING_HEADLINES = {of[0].recipe for of in studies("settings").values()}  # the fast suite's
# a planner each step (~10 s): in test-all; the end game's seed 0 at T = 0.3 is fast below
SETTING_HEADLINES -= {"ppo_drones2_endgame", "ppo_maze_prior_k3"}


@pytest.mark.parametrize(
    ("name", "seed"),
    [
        pytest.param(r, n, marks=() if n == 0 and r in SETTING_HEADLINES else pytest.mark.slow)
        for r in SETTING_RECIPES
        for n in (0, 1, 2)
    ],
)
def test_shipped_setting_agents_reproduce_their_test_and_validation_maps(name, seed):
    """models/<recipe>/seed<s> of each setting's recipes (PROFILE=settings) give, map for
    map, the returns recorded when their rows were made: the first 10 test and validation maps
    of the setting."""
    import json

    from rl_mapping.run.recipes import recipe

    app = recipe(name, f"seed={seed}")
    net, trained, _ = load_agent(str(MODELS / name / f"seed{seed}"), app.env, "cpu")
    assert trained.env == app.env and trained.algo == app.algo and trained.seed == seed
    records = MODELS.parent / "results" / "settings" / SETTING_RECIPES[name][1] / f"seed{seed}"
    for file, map_seed in (("eval_test.json", 0), ("eval.json", app.train.eval_seed)):
        result = evaluate(agent_policy(net), app.env, episodes=10, seed=map_seed, batch_size=10)
        recorded = json.loads((records / file).read_text())["returns"][:10]
        assert result["returns"] == pytest.approx(recorded, abs=1e-4), file


END_GAME_ACTINGS = {"eval.json": 1.0, "eval_validation_greedy.json": 0.0}
END_GAME_ACTINGS["eval_validation_t0.3.json"] = 0.3  # the one the fast suite checks


@pytest.mark.parametrize(
    ("seed", "file"),
    [
        pytest.param(seed, file, marks=() if (seed, t) == (0, 0.3) else pytest.mark.slow)
        for seed in (0, 1, 2)
        for file, t in END_GAME_ACTINGS.items()
    ],
)
def test_the_end_game_agents_reproduce_their_validation_maps(seed, file):
    """models/ppo_drones2_endgame/seed<s> (issue #53, round six: the drones2 headline) give,
    map for map, the validation returns its run recorded, from which the table chose how it
    acts: the first 10 maps from π (eval.json), greedy and at T = 0.3."""
    import json

    from rl_mapping.learners.acting import acting_policy
    from rl_mapping.run.recipes import recipe

    app = recipe("ppo_drones2_endgame", f"seed={seed}")
    folder = MODELS / "ppo_drones2_endgame" / f"seed{seed}"
    net, trained, _ = load_agent(str(folder), app.env, "cpu")
    assert trained.algo == app.algo and trained.algo.prior_weight_lanes == 30.0
    records = MODELS.parent / "results/settings/drones2/ppo_drones2_endgame/runs" / f"seed{seed}"
    policy = acting_policy(net, END_GAME_ACTINGS[file])
    result = evaluate(policy, app.env, episodes=10, seed=app.train.eval_seed, batch_size=10)
    recorded = json.loads((records / file).read_text())["returns"][:10]
    assert result["returns"] == pytest.approx(recorded, abs=1e-4), file


def test_kept_records_are_copied_and_with_overwrite_false_those_there_stay(tmp_path):
    from rl_mapping.run.shipping import keep_run_records

    run_dir, kept = tmp_path / "run", tmp_path / "kept"
    run_dir.mkdir()
    for name, text in (("eval_test.json", "new"), ("eval_test_t0.3.json", "new"), ("x.json", "")):
        (run_dir / name).write_text(text)
    (kept / "seed2").mkdir(parents=True)
    (kept / "seed2" / "eval_test.json").write_text("as made")
    run = {"config": {"seed": 2}, "run_dir": str(run_dir)}
    keep_run_records([run], kept, ("eval_test*.json",), overwrite=False)
    assert (kept / "seed2" / "eval_test.json").read_text() == "as made"
    assert (kept / "seed2" / "eval_test_t0.3.json").read_text() == "new"
    assert not (kept / "seed2" / "x.json").exists()
    keep_run_records([run], kept, ("eval_test*.json",))  # the default replaces it
    assert (kept / "seed2" / "eval_test.json").read_text() == "new"
