"""The run cache: a finished run is never trained twice. A run dir is named by the config
keys that differ from their defaults (`run_key`, hashed); a dir with eval.json and a final
checkpoint is reused, an interrupted one resumes from its last checkpoint. Baselines are cached
as one JSON per policy, env and number of maps. Used by `make reproduce-table` (every profile)
and `make ablations`."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from rl_mapping import checkpoint
from rl_mapping.compose import validate
from rl_mapping.config import ALL_ALGO_DEFAULTS, ConfigError, EnvConfig, TrainApp
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.hardware import resolve_device
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.runs import train_run, train_runs
from rl_mapping.runinfo import git_revision, write_json


def config_hash(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:10]


def changed(values: dict, defaults: dict) -> dict:
    """The entries of `values` that differ from `defaults`."""
    return {k: v for k, v in values.items() if defaults.get(k) != v}


def run_key(app: TrainApp) -> dict:
    """What names a cached run: the config keys that differ from their defaults (so that a
    key added later, at its default, does not rename every cached run), without those that do
    not change its result."""
    key, default = asdict(app), asdict(TrainApp())
    default["algo"] = ALL_ALGO_DEFAULTS  # as when one AlgoConfig held every algorithm's keys
    for group in ("train",):
        for name in ("progress", "resume", "keep_checkpoints"):
            key[group].pop(name, None)
    key.pop("threads", None)
    if "device" in key:  # "auto" names the device it resolves to (cpu here)
        key["device"] = resolve_device(key["device"])
    key["algo"] = {**ALL_ALGO_DEFAULTS, **key["algo"]}  # compared as a whole, as then
    return {
        group: {k: v for k, v in value.items() if default[group].get(k) != v}
        if isinstance(value, dict)
        else value
        for group, value in key.items()
        if value != default.get(group)
    }


# Where `python train.py` puts a run by default (conf/config.yaml's hydra.run.dir): a finished
# run there of the same config is the table's too (`adopted`).
TRAIN_RUNS = Path("outputs/train")


def app_run(app: TrainApp, root: Path, name: str, train_runs_root: Path = TRAIN_RUNS) -> dict:
    """Train and evaluate `app` in `root/<name>-<config hash>`, or reuse that finished run or
    a finished `python train.py` run of the same config (`adopted`); an interrupted run
    resumes from its last checkpoint."""
    run_dir = root / f"{name}-{config_hash(run_key(app))}"
    result = finished(run_dir)
    if result is None and not checkpoint.candidates(run_dir):
        result, run_dir = adopted(app, train_runs_root) or (None, run_dir)
    if result is None:
        resume = bool(checkpoint.candidates(run_dir))
        app = replace(app, train=replace(app.train, resume=resume))
        print(f"training {name} for {app.train.episodes} episodes in {run_dir}")
        result = train_run(app, run_dir)
    result["run_dir"] = str(run_dir)
    return result


def finished(run_dir: Path) -> dict | None:
    """The eval.json of a finished run (with a final checkpoint), else None."""
    done = run_dir / "eval.json"
    if done.is_file() and (run_dir / checkpoint.CHECKPOINT_DIR / checkpoint.FINAL).is_file():
        print(f"reusing {run_dir}")
        return json.loads(done.read_text())
    return None


def adopted(app: TrainApp, train_runs_root: Path = TRAIN_RUNS) -> tuple[dict, Path] | None:
    """A finished run of `python train.py` (under outputs/train/<arch>/seed<s>/) whose recorded
    config has `app`'s run key: e.g. `python train.py +experiment=ppo_drones2 seed=2` is the run
    `make reproduce-table PROFILE=settings TRAIN=1` would make, so the table reuses it."""
    want = config_hash(run_key(app))
    for record in sorted((train_runs_root / app.arch.name / f"seed{app.seed}").glob("*/eval.json")):
        try:
            config = json.loads(record.read_text())["config"]
            theirs = config_hash(run_key(validate(config, TrainApp)))
        except (OSError, ValueError, KeyError, TypeError, ConfigError):
            continue  # a run of an older schema, or not a training record
        if theirs == want and (result := finished(record.parent)) is not None:
            return result, record.parent
    return None


def batch_runs(
    apps: list[TrainApp], root: Path, name: str, train_runs_root: Path = TRAIN_RUNS
) -> list[dict]:
    """Runs that differ in their seed only, in `root/<name>-seed<s>-<hash>`: finished ones
    reused (or a finished `python train.py` run of the same config: `adopted`), the others
    trained in one batch (`onpolicy.train_many`, each learner bit for bit its lone run; DAgger
    and staggered runs one after another)."""
    dirs = [root / f"{name}-seed{a.seed}-{config_hash(run_key(a))}" for a in apps]
    results: list[dict | None] = [finished(d) for d in dirs]
    for i, app in enumerate(apps):
        if results[i] is None and not checkpoint.candidates(dirs[i]):
            results[i], dirs[i] = adopted(app, train_runs_root) or (None, dirs[i])
    todo = [i for i, r in enumerate(results) if r is None]
    if todo:
        resume = any(checkpoint.candidates(dirs[i]) for i in todo)
        batch = [replace(apps[i], train=replace(apps[i].train, resume=resume)) for i in todo]
        seeds = [apps[i].seed for i in todo]
        print(f"training {name} seeds {seeds} together for {apps[0].train.episodes} episodes")
        for i, result in zip(todo, train_runs(batch, [dirs[i] for i in todo]), strict=True):
            results[i] = result
    return [{**r, "run_dir": str(d)} for d, r in zip(dirs, results, strict=True) if r is not None]


def baseline_run(
    name: str,
    device: str,
    root: Path,
    maps: int,
    env: EnvConfig | None = None,
    policy: PolicyConfig | None = None,
    seed: int = 0,
) -> dict:
    """`maps` held-out maps of `seed` (0: Table 1's) of the baseline `name` (configured by
    `policy`; None: its defaults), cached in `root/baselines/` under the env and policy keys
    that differ from their defaults (a key added later, at its default, keeps every cached
    evaluation)."""
    env = env or EnvConfig()
    policy = policy or PolicyConfig(name=name)
    key: dict[str, Any] = {
        "env": changed(asdict(env), asdict(EnvConfig())),
        "policy": changed(asdict(policy), asdict(PolicyConfig())),
    }
    if seed:  # the test maps' key stays as it was
        key["eval_seed"] = seed
    path = root / "baselines" / f"{name}-{maps}-{config_hash(key)}.json"
    if path.is_file():
        return json.loads(path.read_text())
    desc = f"{name} (maps of seed {seed})"
    result = evaluate(
        make_policy(name, policy), env, maps, seed, device=device, progress=True, desc=desc
    )
    result.update(policy=name, env=asdict(env), eval_seed=seed, git=git_revision())
    write_json(path, result)
    return result
