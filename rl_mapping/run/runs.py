"""Whole runs: train then evaluate on held-out maps, or evaluate a policy; both write
eval.json into their run dir. Used by train.py, evaluate.py and `make reproduce-table`."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import Any

from rl_mapping import checkpoint
from rl_mapping.config import ConfigError, TrainApp
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.render import episode_gif
from rl_mapping.env.seeding import eval_episode
from rl_mapping.eval_config import EvalApp
from rl_mapping.hardware import check_memory, resolve_device
from rl_mapping.learners import a2c, imitation, ppo, staggered
from rl_mapping.learners.acting import Searched, agent_policy
from rl_mapping.learners.learner import NonFiniteError, rollout_bytes
from rl_mapping.learners.loading import load_agent
from rl_mapping.learners.onpolicy import train_many
from rl_mapping.learners.resuming import init_weights, resume_state
from rl_mapping.learners.tb import Logger
from rl_mapping.policies.evaluation import evaluate, format_summary
from rl_mapping.policies.registry import ORACLES, make_policy
from rl_mapping.run.cli import refusals
from rl_mapping.runinfo import git_revision, run_lock, say, write_json


def train_run(app: TrainApp, run_dir: Path) -> dict[str, Any]:
    """Train (or resume) in `run_dir`, evaluate on held-out maps, write eval.json."""
    return train_runs([app], [run_dir])[0]


def train_runs(apps: list[TrainApp], run_dirs: list[Path]) -> list[dict[str, Any]]:
    """Train learners that differ in their seed only in one batch (`onpolicy.train_many`; DAgger
    and staggered runs one after another), then evaluate each and write its eval.json. Each
    run dir is locked while it is written."""
    device = resolve_device(apps[0].device)  # a missing device fails before any file is made
    for app, run_dir in zip(apps, run_dirs, strict=True):
        preflight(app, run_dir, device)
    with ExitStack() as locks:
        for run_dir in run_dirs:
            locks.enter_context(run_lock(run_dir))
        return _train_runs(apps, run_dirs)


def preflight(app: TrainApp, run_dir: Path, device: str) -> None:
    """Every refusal a run can meet before it trains, checked before anything is written into
    `run_dir` (no lock file, no TensorBoard events): a fresh run into a dir with checkpoints,
    a resume that finds nothing or another config, weights to start from that do not fit."""
    if not app.train.resume and checkpoint.candidates(run_dir):
        raise ConfigError(
            f"run dir {run_dir} already has checkpoints: pass train.resume=true to "
            "continue it, or hydra.run.dir=<another dir> for a new run"
        )
    if app.algo.name == "dagger":
        imitation.check_buffers(app)
        imitation.make_teacher(app, device)  # a learned teacher must load and fit the env
    else:
        check_memory(rollout_bytes(app), "train.num_envs / train.n_steps / env.size", "the rollout")
    if app.train.resume and app.algo.name != "dagger":
        resume_state(app, Path(run_dir), device)
    if getattr(app.algo, "init", None):
        init_weights(app, device)


def lockstep(apps, run_dirs, loggers, update):
    """S learners in one lock-step batch (`onpolicy.train_many`); staggered envs one learner
    at a time (`train.stagger`: each has its own envs)."""
    if apps[0].train.stagger:
        return [
            staggered.train(a, d, log, update)
            for a, d, log in zip(apps, run_dirs, loggers, strict=True)
        ]
    return train_many(apps, list(run_dirs), loggers, update_fn=update)


def dagger(apps, run_dirs, loggers, update=None):
    """Imitation runs one after another (each its own teacher and replay)."""
    return [imitation.train(a, d, log) for a, d, log in zip(apps, run_dirs, loggers, strict=True)]


# algo.name → (trainer, its update): one learner is one entry here and one file.
LEARNERS = {
    "a2c": (lockstep, a2c.update),
    "ppo": (lockstep, ppo.update),
    "dagger": (dagger, None),
}


def _train_runs(apps: list[TrainApp], run_dirs: list[Path]) -> list[dict[str, Any]]:
    loggers = [Logger(run_dir, asdict(app)) for app, run_dir in zip(apps, run_dirs, strict=True)]
    try:
        trainer, update = LEARNERS[apps[0].algo.name]
        trained = trainer(apps, run_dirs, loggers, update)
        return [
            _evaluate(app, run_dir, logger, net, result)
            for app, run_dir, logger, (net, result) in zip(
                apps, run_dirs, loggers, trained, strict=True
            )
        ]
    finally:
        for logger in loggers:
            logger.close()


def _evaluate(app: TrainApp, run_dir: Path, logger: Logger, net, result: dict) -> dict[str, Any]:
    summary = {"policy": app.arch.name, **result, "config": asdict(app), "git": git_revision()}
    averaged = checkpoint.average_run(run_dir, app.train.average_last)
    if averaged is not None:  # the run's agent is its saves' mean
        state = checkpoint.load(averaged, next(net.parameters()).device)
        net.load_state_dict(state["model"])
        summary["averaged"] = state["averaged"]
    if app.train.eval_episodes:
        net.eval()
        held_out = evaluate(
            agent_policy(net),
            app.env,
            app.train.eval_episodes,
            app.train.eval_seed,
            device=resolve_device(app.device),
            progress=app.train.progress,
            desc="held-out eval",
        )
        summary.update(held_out, eval_seed=app.train.eval_seed)
        say(format_summary(app.arch.name, held_out))
        logger.hparams(
            asdict(app),
            {"hparams/heldout_return": held_out["mean"], "hparams/last100": result["last100_mean"]},
        )
    shown = min(100, result["episodes_trained"])
    say(
        f"{app.arch.name}: last {shown} training episodes {result['last100_mean']:.2f} ± "
        f"{result['last100_std']:.2f}; {result['episodes_trained']} episodes in "
        f"{result['train_seconds']:.0f} s ({result['samples_per_second']:.0f} samples/s)"
    )
    write_json(run_dir / "eval.json", summary)
    return summary


def eval_run(app: EvalApp, run_dir: Path) -> dict[str, Any]:
    """Evaluate a baseline or a checkpoint on held-out maps, write eval.json."""
    device = resolve_device(app.eval.device)
    from rl_mapping.env import fused

    rows = min(app.eval.batch_size, app.eval.episodes) * app.env.num_agents
    fused.check_request(app.env, rows, device, "eval.batch_size × env.num_agents envs")
    extra: dict[str, Any] = {}
    if app.policy.name == "checkpoint":
        assert app.policy.path is not None  # PolicyConfig checks it
        net, trained, file = load_agent(app.policy.path, app.env, device, app.policy.transfer)
        cfg = app.policy
        if cfg.search_weight > 0:
            policy: Any = Searched.from_config(net, cfg)
        else:
            policy = agent_policy(net, cfg.greedy, cfg.temperature)
        members = getattr(net, "members", None)
        arch = f"{trained.arch.name} ensemble of {len(members)}" if members else trained.arch.name
        t = cfg.temperature
        mode = "greedy" if cfg.greedy else "sampled" if t == 1 else f"sampled at T={t:g}"
        if cfg.search_weight > 0:
            final = cfg.search_weight_final
            weight = f"{cfg.search_weight:g}" + ("" if final is None else f" to {final:g}")
            mode += f", horizon-{cfg.horizon} search at weight {weight}"
            if cfg.pull != "nearest" or cfg.truncate:
                mode += f" ({cfg.pull} pull{', truncated' if cfg.truncate else ''})"
        name = f"{arch} ({mode})"
        extra = {"checkpoint": str(file), "trained_config": asdict(trained)}
    elif app.policy.name == "python":
        from rl_mapping.policies.custom import load_policy

        assert app.policy.target is not None  # PolicyConfig checks it
        policy, name = load_policy(app.policy.target), app.policy.target
    else:
        policy, name = make_policy(app.policy.name, app.policy), app.policy.name
        if name in ORACLES:
            name += " (oracle: plans on the true map)"
    if app.render.gif:  # first, so that it is there in seconds, whatever the evaluation takes
        gif = Path(app.render.gif)
        gif = gif if gif.is_absolute() else run_dir / gif  # into the run dir, not the cwd
        env = MappingEnv(app.env, 1, device)
        env.reset(seed=app.eval.seed, episodes=[eval_episode(app.render.episode)])
        fresh = app.policy.name != "checkpoint"  # a planner with memory: its own copy
        shown = make_policy(app.policy.name, app.policy) if fresh else policy
        title = f"{name} on held-out map {app.render.episode} (seed {app.eval.seed})"
        total = episode_gif(shown, env, title, str(gif))
        say(f"wrote {gif} (return {total:.2f})")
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
    say(format_summary(name, result))
    return out


def set_threads(threads: int) -> None:
    """torch's CPU threads for this process (0: leave torch's default)."""
    if threads:
        import torch

        torch.set_num_threads(threads)


@contextmanager
def exit_codes() -> Iterator[None]:
    """For the command lines: a bad config or checkpoint exits 2, a non-finite loss 3, a
    stop by signal 128 + signal (SIGINT 130, SIGTERM 143), a file system error (full disk,
    read-only dir) 1, each with one line on stderr instead of a traceback."""
    try:
        with refusals(checkpoint.CheckpointError):  # exit 2 or 1 (cli.refusals)
            yield
    except NonFiniteError as err:
        say(f"error: {err}", file=sys.stderr)
        sys.exit(3)
    except KeyboardInterrupt as err:
        signum = int(getattr(err, "signum", 2))
        what = {2: "SIGINT (Ctrl-C)", 15: "SIGTERM"}.get(signum, f"signal {signum}")
        detail = f": {err}" if str(err) else ""
        say(f"interrupted by {what}{detail}; what was saved is kept", file=sys.stderr)
        sys.exit(128 + signum)  # 130 on SIGINT, 143 on SIGTERM


def time_to(evals: list[dict], mark: float) -> float | None:
    """Training seconds until the held-out curve first reaches `mark` (None: never)."""
    for e in evals:
        if e["return"] >= mark:
            return e["train_seconds"]
    return None
