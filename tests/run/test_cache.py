"""run/cache.py: the run and evaluation cache's keys, and the train.py runs it adopts."""


def test_cache_keys_name_only_what_differs_from_the_defaults():
    """A key added later at its default must not rename a cached run or evaluation."""
    from rl_mapping.config import ArchConfig, EnvConfig, TrainApp
    from rl_mapping.run.cache import changed, run_key

    assert changed({"a": 1, "b": 2}, {"a": 1, "b": 3}) == {"b": 2}
    key = run_key(TrainApp(arch=ArchConfig(name="cnn"), seed=2, device="auto"))
    assert key["arch"] == {"name": "cnn"} and key["seed"] == 2 and key["train"] == {}
    assert key["device"] in ("cpu", "cuda")  # "auto" names the device it resolves to
    assert run_key(TrainApp(env=EnvConfig(time_channel=True)))["env"] == {"time_channel": True}


def test_a_train_py_run_of_the_same_config_is_the_tables_run(tmp_path, monkeypatch):
    """`python train.py +experiment=<recipe> seed=S` writes under outputs/train/<arch>/seed<S>/:
    the table's cache finds that finished run when its recorded config has the same run key,
    and trains anew for any other config (here another seed's or another length's)."""
    from dataclasses import replace

    from rl_mapping.compose import validate
    from rl_mapping.config import TrainApp
    from rl_mapping.run import cache
    from rl_mapping.run.runs import train_run

    app = validate(
        {
            "env": {"size": 6, "episode_length": 20},
            "arch": {"name": "mlp"},
            "train": {"episodes": 16, "num_envs": 8, "n_steps": 5, "eval_episodes": 4},
            "device": "cpu",
            "seed": 3,
        },
        TrainApp,
    )
    theirs = tmp_path / "train" / "mlp" / "seed3" / "2026-12-21_15-00-00-000000"
    train_run(replace(app, train=replace(app.train, progress=False)), theirs)
    trained = []
    monkeypatch.setattr(cache, "train_run", lambda a, d: trained.append(d) or {"mean": 0.0})
    found = cache.app_run(app, tmp_path / "cache", "mine", train_runs_root=tmp_path / "train")
    assert found["run_dir"] == str(theirs) and not trained
    for other in (replace(app, seed=4), replace(app, train=replace(app.train, episodes=24))):
        cache.app_run(other, tmp_path / "cache", "mine", train_runs_root=tmp_path / "train")
    assert len(trained) == 2
    # Table 1's seeds, trained in one batch, adopt it too; the other seed is trained
    batched: list[list] = []
    monkeypatch.setattr(cache, "train_runs", lambda apps, dirs: batched.append(dirs) or [{}])
    runs = cache.batch_runs([app, replace(app, seed=4)], tmp_path / "b", "mlp", tmp_path / "train")
    assert runs[0]["run_dir"] == str(theirs) and runs[0]["mean"] == found["mean"]
    assert len(batched) == 1 and [d.name.split("-")[1] for d in batched[0]] == ["seed4"]
