"""The trained agents shipped in models/ load and run (TRAIN=0 of make reproduce-table)."""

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
@pytest.mark.parametrize(
    ("name", "recipe", "seed"),
    [(n, r, s) for n, r in (("dart", "RECIPE"), ("dagger", "HORIZON")) for s in (0, 1, 2)],
)
def test_shipped_beyond_agents_reproduce_their_rows(name, recipe, seed):
    """models/<dart|dagger>/seed<s> gives, map for map, the returns its run recorded (the
    first 20 of the 1000 held-out maps behind results/beyond/table.json, TRAIN=0's rows)."""
    import json

    from rl_mapping.experiments import beyond_runs

    env = getattr(beyond_runs, recipe).env
    net, app, _ = load_agent(str(MODELS / name / f"seed{seed}"), env, "cpu")
    assert app.algo.name == "dagger" and app.arch.name == "egocentric" and app.seed == seed
    assert app.algo == getattr(beyond_runs, recipe).algo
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

    from rl_mapping.experiments import beyond_runs
    from rl_mapping.learners.nets import Ensemble

    assert set(beyond_runs.ENSEMBLE_FOLDERS) == {5, 3} and beyond_runs.ENSEMBLE == 5
    folder = MODELS / beyond_runs.ENSEMBLE_FOLDERS[K] / f"seed{seed}"
    net, _, _ = load_agent(str(folder), beyond_runs.RECIPE.env, "cpu")
    assert isinstance(net, Ensemble) and len(net.members) == K
    recorded = json.loads((folder / "eval.json").read_text())
    assert recorded["members"] == list(range(seed * K, (seed + 1) * K))
    members = json.loads((folder / "ensemble.json").read_text())["members"]
    assert [(folder / m).resolve() for m in members] == [
        (MODELS / "dart" / f"seed{s}").resolve() for s in recorded["members"]
    ]
    result = evaluate(agent_policy(net), beyond_runs.RECIPE.env, episodes=10, batch_size=10)
    assert result["returns"] == pytest.approx(recorded["returns"][:10], abs=1e-4)


@pytest.mark.slow  # a horizon-4 search each step: ~1 min a seed and row
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("row", ["dart_ensemble_search", "dart_ensemble_timed_search"])
def test_the_search_rows_reproduce_their_records(seed, row):
    """models/dart_ensemble/seed<e> acting with beyond_runs.SEARCHES[row] gives, map for map, the
    first 10 returns of the test and validation records behind that row, and those records
    were made with that search and those students."""
    import json

    import torch

    from rl_mapping.experiments import beyond_runs

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as the records were made: a sampled map can hinge on a near-tie
    try:
        folder = MODELS / "dart_ensemble" / f"seed{seed}"
        net, _, _ = load_agent(str(folder), beyond_runs.RECIPE.env, "cpu")
        records = MODELS.parent / "results" / "beyond" / "runs" / beyond_runs.records_of(row)
        members = json.loads((folder / "eval.json").read_text())["members"]
        search = beyond_runs.SEARCHES[row]
        for eval_seed, name in (
            (0, "eval.json"),
            (beyond_runs.VALIDATION_SEED, "eval_validation.json"),
        ):
            recorded = json.loads((records / f"seed{seed}" / name).read_text())
            assert recorded["members"] == members and recorded["seed"] == eval_seed
            assert recorded["search"] == beyond_runs.search_settings(search)
            result = evaluate(
                beyond_runs.search_policy(net, search), beyond_runs.RECIPE.env, 10, eval_seed
            )
            assert result["returns"] == pytest.approx(recorded["returns"][:10], abs=1e-4)
    finally:
        torch.set_num_threads(threads)


def test_the_plain_search_keeps_the_name_of_its_records():
    """The plain row's records name its search by three settings (so they stay reused); the
    timed row's add the options it sets, and its evaluate.py overrides name them all."""
    from rl_mapping.experiments import beyond_runs

    assert beyond_runs.search_settings(beyond_runs.SEARCH) == {
        "search_weight": 2.0,
        "horizon": 4,
        "distance_cost": 0.3,
    }
    timed = beyond_runs.search_settings(beyond_runs.TIMED)
    assert timed["search_weight_final"] == 4.0 and timed["pull"] == "richest" and timed["truncate"]
    assert beyond_runs.search_overrides(beyond_runs.TIMED) == (
        "policy.search_weight=1 policy.search_weight_final=4 policy.horizon=4 "
        "policy.distance_cost=0.3 policy.pull=richest policy.truncate=true"
    )


@pytest.mark.slow  # 3 ensembles of 5
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_expert_iteration_ensembles_name_their_students_and_teachers_and_reproduce(seed):
    """models/dart_search_ensemble/seed<e> is students 5e … 5e + 4 of models/dart_search/, each
    fine-tuned by EXPERT from models/dart/seed<s> towards models/dart_ensemble/seed<e>
    searching; acting as one, they give map for map the returns behind the row (its first 10
    test maps) and their validation record's."""
    import json
    from dataclasses import replace

    from rl_mapping.experiments import beyond_runs
    from rl_mapping.learners.nets import Ensemble

    folder = MODELS / "dart_search_ensemble" / f"seed{seed}"
    net, _, _ = load_agent(str(folder), beyond_runs.RECIPE.env, "cpu")
    assert isinstance(net, Ensemble) and len(net.members) == beyond_runs.ENSEMBLE
    recorded = json.loads((folder / "eval.json").read_text())
    assert recorded["members"] == list(range(seed * 5, seed * 5 + 5))
    for s in recorded["members"]:
        _, app, _ = load_agent(
            str(MODELS / "dart_search" / f"seed{s}"), beyond_runs.RECIPE.env, "cpu"
        )
        wanted = replace(
            beyond_runs.EXPERT.algo,
            init=f"models/dart/seed{s}",
            teacher_path=f"models/dart_ensemble/seed{seed}",
        )
        assert app.seed == s and app.algo == wanted and app.env == beyond_runs.RECIPE.env
    records = MODELS.parent / "results" / "beyond" / "runs" / "dart_search_ensemble"
    for eval_seed, name in (
        (0, "eval.json"),
        (beyond_runs.VALIDATION_SEED, "eval_validation.json"),
    ):
        recorded = json.loads((records / f"seed{seed}" / name).read_text())
        result = evaluate(agent_policy(net), beyond_runs.RECIPE.env, 10, eval_seed, batch_size=10)
        assert result["returns"] == pytest.approx(recorded["returns"][:10], abs=1e-4), name


def test_expert_students_count_the_imitation_they_started_from(tmp_path):
    """TRAIN=0: the shipped fine-tuned students' records, each with its own training time
    plus that of the student it started from (the row's train_seconds is all of it)."""
    from types import SimpleNamespace

    from rl_mapping.experiments import beyond_runs

    base = beyond_runs.member_records(15)
    tuned = beyond_runs.member_records(15, "dart_search")
    expert = beyond_runs.expert_students(base, [], SimpleNamespace(train=0), "cpu", tmp_path)
    assert [r["config"]["seed"] for r in expert] == list(range(15))
    for run, own, start in zip(expert, tuned, base, strict=True):
        assert run["train_seconds"] == own["train_seconds"] + start["train_seconds"]
        assert 0 < own["train_seconds"] < start["train_seconds"]  # a short fine-tuning


def test_beyond_train_0_reads_the_lever_records_and_names_what_is_missing(tmp_path):
    """TRAIN=0 of PROFILE=beyond: the lever rows without shipped weights come from their
    committed records (each seed's eval.json with its held-out curve); a missing shipped agent
    or record is refused with the path and the command that makes it."""
    from rl_mapping.experiments import beyond, beyond_runs

    runs = beyond_runs.recorded_runs(MODELS.parent / "results" / "beyond" / "runs" / "ppo")
    assert [r["config"]["seed"] for r in runs] == [0, 1, 2]
    assert all(r["evals"] and r["train_seconds"] > 0 and len(r["returns"]) == 1000 for r in runs)
    rows = beyond.agent_rows(runs, "cpu", "dagger_ppo", beyond_runs.HORIZON.env, with_greedy=False)
    assert rows[0]["seeds"] == 3 and rows[0]["mean"] == pytest.approx(
        sum(r["mean"] for r in runs) / 3
    )
    with pytest.raises(SystemExit, match="PROFILE=beyond"):
        beyond_runs.recorded_runs(tmp_path)
    with pytest.raises(SystemExit, match="TRAIN=1 SHIP=1"):
        beyond_runs.shipped_agents("no_such_row", beyond_runs.RECIPE.env, "cpu", 3)


def test_ensemble_runs_group_the_students_and_reuse_an_evaluation_of_the_same_ones(
    tmp_path, monkeypatch
):
    """Students eK … eK + K − 1 make ensemble e; its 1000-map evaluation is cached in its
    folder while the folder names the same students; a shipped folder naming others is
    refused."""
    from rl_mapping.experiments import beyond_runs

    calls = []

    def fake_evaluate(policy, env, episodes, **kw):
        calls.append(episodes)
        return {"mean": 1.0, "returns": [1.0] * episodes}

    monkeypatch.setattr(beyond_runs, "evaluate", fake_evaluate)
    K = beyond_runs.ENSEMBLE
    students = [
        {
            "config": {"seed": s},
            "run_dir": str(MODELS / "dart" / f"seed{s % 3}"),
            "train_seconds": 10.0,
            "episodes_trained": 1500,
        }
        for s in range(2 * K)
    ]
    folders = [tmp_path / "e0", tmp_path / "e1"]
    runs = beyond_runs.ensemble_runs(students, folders, "cpu")
    assert calls == [1000, 1000] and [r["config"]["members"] for r in runs] == [
        list(range(K)),
        list(range(K, 2 * K)),
    ]
    assert runs[0]["train_seconds"] == 10.0 * K and runs[0]["episodes_trained"] == 1500 * K
    beyond_runs.ensemble_runs(students, folders, "cpu")
    assert calls == [1000, 1000]  # reused
    beyond_runs.ensemble_runs(students[K:] + students[:K], folders, "cpu")
    assert calls == [1000] * 4  # other students: evaluated anew
    with pytest.raises(SystemExit, match="does not name the students"):
        beyond_runs.ensemble_runs(students[1:] + students[:1], folders, "cpu", shipped=True)


def test_beyond_curves_draw_from_the_committed_records(tmp_path):
    """learning_curves.png can be redrawn from what is committed: each student's held-out
    curve (results/beyond/runs/dart/) and the table's rows, the ensemble's level among them."""
    import json

    from rl_mapping.experiments import beyond, beyond_runs

    root = MODELS.parent / "results" / "beyond"
    runs = beyond_runs.recorded_runs(root / "runs" / "dart")
    rows = json.loads((root / "table.json").read_text())["rows"]
    first = ["dart_ensemble_timed_search", "dart_ensemble_search", "dart_ensemble"]
    assert [r["approach"] for r in rows[:4]] == [*first, "dart_search_ensemble"]
    assert all(r["evals"] for r in runs)
    beyond.plot_beyond_curves(runs, rows, tmp_path / "curves.png")
    assert (tmp_path / "curves.png").stat().st_size > 10_000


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
}
SETTING_HEADLINES = {of[0].recipe for of in studies("settings").values()}  # the fast suite's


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


def test_the_search_row_is_read_from_its_records_and_its_gain_is_paired_by_seed(
    tmp_path, monkeypatch
):
    """The first row pools its records per seed (evaluated once, then reused while they name
    the same students and search); what it buys is its seed means minus the ensemble's."""
    from rl_mapping.experiments import beyond, beyond_runs

    calls = []

    def fake_evaluate(policy, env, episodes, seed, **kw):
        calls.append(seed)
        return {"mean": 10.0 + seed, "returns": [10.0 + seed] * episodes, "seed": seed}

    monkeypatch.setattr(beyond_runs, "COMMITTED", tmp_path)
    monkeypatch.setattr(beyond_runs, "evaluate", fake_evaluate)
    monkeypatch.setattr(beyond_runs, "load_agent", lambda *a, **k: (None, None, None))
    ensembles = [
        {
            "config": {"seed": e, "members": list(range(5 * e, 5 * e + 5))},
            "run_dir": f"models/dart_ensemble/seed{e}",
            "train_seconds": 100.0,
            "episodes_trained": 7500,
        }
        for e in range(3)
    ]
    row = beyond.search_row(ensembles, "cpu")
    assert calls == [0, 0, 0, 1, 1, 1] and row["selected_on"] == beyond_runs.VALIDATION_SEED
    assert row["mean"] == 10.0 and row["validation_mean"] == 11.0 and row["seeds"] == 3
    assert row["train_seconds"] == 300.0 and row["students_selected_on"] == 0
    search = beyond_runs.SEARCH
    assert row["evaluate"].endswith(
        f"policy.search_weight={search.search_weight:g} policy.horizon={search.horizon} "
        f"policy.distance_cost={search.distance_cost:g}"
    )
    assert beyond.search_row(ensembles, "cpu") == row and len(calls) == 6  # reused
    alone = {
        "approach": "dart_ensemble",
        "seed_means": [9.0, 8.0, 10.0],
        "validation_seed_means": [11.0, 11.0, 11.0],
    }
    gain = beyond.search_gain([row, alone])
    assert gain["test"]["seeds"] == [1.0, 2.0, 0.0] and gain["test"]["mean"] == 1.0
    assert gain["validation"] == {"seeds": [0.0, 0.0, 0.0], "mean": 0.0, "std": 0.0}


def test_the_expert_row_is_chosen_on_validation_and_names_its_shipped_weights(
    tmp_path, monkeypatch
):
    """The expert-iteration row: its own choices on the validation maps (its students' recipe,
    before the protocol, on the test maps), the validation mean from its records, and the
    evaluate.py overrides of its shipped ensemble."""
    import json

    from rl_mapping.experiments import beyond, beyond_runs

    monkeypatch.setattr(beyond_runs, "COMMITTED", tmp_path)
    experts = []
    for e in range(3):
        record = tmp_path / "runs" / "dart_search_ensemble" / f"seed{e}" / "eval_validation.json"
        record.parent.mkdir(parents=True)
        record.write_text(json.dumps({"mean": 20.0 + e, "returns": [20.0 + e] * 4}))
        experts.append(
            {
                "config": {"seed": e, "members": list(range(5 * e, 5 * e + 5))},
                "run_dir": f"models/dart_search_ensemble/seed{e}",
                "mean": 10.0 + e,
                "returns": [10.0 + e] * 4,
                "train_seconds": 100.0,
                "episodes_trained": 1600,
                "shipped": True,
            }
        )
    row = beyond.expert_row(experts, "cpu")
    assert row["approach"] == "dart_search_ensemble" and row["signal"] == "imitation+search"
    assert row["selected_on"] == beyond_runs.VALIDATION_SEED and row["students_selected_on"] == 0
    assert row["mean"] == 11.0 and row["validation_mean"] == 21.0 and row["seeds"] == 3
    assert row["train_seconds"] == 300.0
    assert "policy.path=models/dart_search_ensemble/seed0" in row["evaluate"]


def test_the_beyond_pages_are_their_table():
    """results/beyond/table.md and summary.md (README's paragraph) are beyond.py's rendering of
    table.json: no figure on them is typed by hand."""
    import json

    from rl_mapping.experiments.beyond import summary_markdown, table_markdown

    root = MODELS.parent / "results" / "beyond"
    table = json.loads((root / "table.json").read_text())
    assert table_markdown(table) == (root / "table.md").read_text()
    assert summary_markdown(table) == (root / "summary.md").read_text()
    assert table["rows"][0]["evaluate"] in summary_markdown(table)
