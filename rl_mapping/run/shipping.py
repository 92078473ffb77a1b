"""The trained agents shipped in models/: exporting a run's weights and records there
(`make reproduce-table SHIP=1`), evaluating them anew (`TRAIN=0`), and keeping a run's JSON
records beside a table (results/<profile>/runs/) so it can be rebuilt without outputs/."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from rl_mapping import checkpoint
from rl_mapping.config import EnvConfig
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.runinfo import REPO

SHIPPED = REPO / "models"
# What a shipped seed keeps from its training run's eval.json (models/<arch>/seed<s>/): the
# held-out returns are evaluated anew from the weights, the training figures cannot be.
TRAINING_RECORD = ("train_seconds", "learners_in_batch", "evals", "notebook_window_mean")


def shipped_runs(arch: str, device: str, episodes: int) -> list[dict]:
    """Evaluate the checkpoints shipped for `arch` (TRAIN=0): one per training seed in
    models/<arch>/seed<s>/, or a single one in models/<arch>/. [] when none is shipped."""
    base = SHIPPED / arch
    folders = sorted(base.glob("seed*")) or [base]
    return [
        shipped_run(folder, arch, device, episodes)
        for folder in folders
        if (folder / checkpoint.CHECKPOINT_DIR).is_dir()
    ]


def shipped_run(
    folder: Path, arch: str, device: str, episodes: int, env: EnvConfig | None = None
) -> dict:
    """One shipped checkpoint on `episodes` held-out maps of `env` (default: the paper's),
    with the training figures of the run's own eval.json beside it (if shipped)."""
    env = env or EnvConfig()
    net, app, file = load_agent(str(folder), env, device)
    state = checkpoint.load(file)
    history = state["history"]
    result = evaluate(
        agent_policy(net),
        env,
        episodes,
        device=device,
        progress=True,
        desc=f"{arch} {folder.name} (shipped)",
    )
    record = folder / "eval.json"
    trained = json.loads(record.read_text()) if record.is_file() else {}
    return {
        **{key: trained[key] for key in TRAINING_RECORD if key in trained},
        **result,
        "policy": arch,
        "episodes_trained": state["episode"],
        "updates": state["update"],
        "last100_mean": float(np.mean(history[-100:])),
        "last100_std": float(np.std(history[-100:])),
        "run_dir": str(folder),
        "config": asdict(app),
    }


def ship(runs: list[dict], arch: str) -> None:
    """Export each run's final weights, its eval.json and its maze evaluations to
    models/<arch>/seed<s>/, what TRAIN=0 evaluates (`make reproduce-table SHIP=1`)."""
    for run in runs:
        checkpoint.export(run["run_dir"], SHIPPED / arch / f"seed{run['config']['seed']}")
        print(f"shipped {run['run_dir']} to {SHIPPED / arch}")
    keep_run_records(runs, SHIPPED / arch, ("eval.json", "eval_prims_*"))


def keep_run_records(
    runs: list[dict],
    folder: Path,
    patterns: tuple[str, ...] = ("eval.json", "eval_greedy.json", "train_returns.json"),
    overwrite: bool = True,
) -> None:
    """Copy each run's JSON records matching `patterns` (default: held-out returns, greedy
    returns, training curve) to `folder/seed<s>/`, committed with the table so that it can be
    rebuilt without outputs/ (`overwrite=False`: a record already there stays as made)."""
    import shutil

    for run in runs:
        seed = run["config"]["seed"]
        for pattern in patterns:
            for source in sorted(Path(run["run_dir"]).glob(pattern)):
                (folder / f"seed{seed}").mkdir(parents=True, exist_ok=True)
                if overwrite or not (folder / f"seed{seed}" / source.name).exists():
                    shutil.copyfile(source, folder / f"seed{seed}" / source.name)
