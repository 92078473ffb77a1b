"""Whole runs: train then evaluate on held-out maps, or evaluate a policy; both write
eval.json into their run dir. Used by train.py, evaluate.py and `make reproduce-table`."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import Any

from rl_mapping import checkpoint
from rl_mapping.a2c import NonFiniteError, agent_policy, train
from rl_mapping.baselines import BASELINES
from rl_mapping.config import ConfigError, EvalApp, TrainApp, resolve_device
from rl_mapping.evaluation import evaluate, format_summary, load_agent
from rl_mapping.runinfo import git_revision, write_json
from rl_mapping.tb import Logger


def train_run(app: TrainApp, run_dir: Path) -> dict[str, Any]:
    """Train (or resume) in `run_dir`, evaluate on held-out maps, write eval.json."""
    if not app.train.resume and checkpoint.candidates(run_dir):
        raise ConfigError(
            f"run dir {run_dir} already has checkpoints: pass train.resume=true to continue "
            "it, or hydra.run.dir=<another dir> for a new run"
        )
    logger = Logger(run_dir, asdict(app))
    try:
        summary = _train_and_evaluate(app, run_dir, logger)
    finally:
        logger.close()
    return summary


def _train_and_evaluate(app: TrainApp, run_dir: Path, logger: Logger) -> dict[str, Any]:
    result = train(app, run_dir, logger)
    net = result.pop("net")
    summary = {"policy": app.arch.name, **result, "config": asdict(app), "git": git_revision()}
    if app.train.eval_episodes:
        net.eval()
        held_out = evaluate(
            agent_policy(net),
            app.env,
            app.train.eval_episodes,
            device=resolve_device(app.device),
            progress=app.train.progress,
            desc="held-out eval",
        )
        summary.update(held_out)
        print(format_summary(app.arch.name, held_out))
        logger.hparams(
            asdict(app),
            {"hparams/heldout_return": held_out["mean"], "hparams/last100": result["last100_mean"]},
        )
    print(
        f"{app.arch.name}: last 100 training episodes {result['last100_mean']:.2f} ± "
        f"{result['last100_std']:.2f}; {result['episodes_trained']} episodes in "
        f"{result['train_seconds']:.0f} s ({result['samples_per_second']:.0f} samples/s)"
    )
    write_json(run_dir / "eval.json", summary)
    return summary


def eval_run(app: EvalApp, run_dir: Path) -> dict[str, Any]:
    """Evaluate a baseline or a checkpoint on held-out maps, write eval.json."""
    device = resolve_device(app.eval.device)
    extra: dict[str, Any] = {}
    if app.policy.name == "checkpoint":
        assert app.policy.path is not None  # PolicyConfig checks it
        net, trained, file = load_agent(app.policy.path, app.env, device, app.policy.transfer)
        policy = agent_policy(net, app.policy.greedy)
        name = f"{trained.arch.name} ({'greedy' if app.policy.greedy else 'sampled'})"
        extra = {"checkpoint": str(file), "trained_config": asdict(trained)}
    else:
        policy, name = BASELINES[app.policy.name], app.policy.name
    result = evaluate(
        policy,
        app.env,
        app.eval.episodes,
        app.eval.seed,
        app.eval.batch_size,
        device,
        app.eval.progress,
        desc=name,
    )
    out = {"policy": name, **result, **extra, "config": asdict(app), "git": git_revision()}
    write_json(run_dir / "eval.json", out)
    print(format_summary(name, result))
    return out


@contextmanager
def exit_codes() -> Iterator[None]:
    """For the command lines: a bad config or checkpoint exits 2, a non-finite loss 3, an
    interruption 130, each with one line on stderr instead of a traceback."""
    try:
        yield
    except (ConfigError, checkpoint.CheckpointError) as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    except NonFiniteError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(3)
    except KeyboardInterrupt as err:
        print(f"interrupted: {err}", file=sys.stderr)
        sys.exit(130)
