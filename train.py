"""Train an actor-critic: `python train.py arch=resnet` (Hydra; see conf/config.yaml).

Each run gets its own dir, `outputs/train/<arch>/seed<seed>/<date_time>`: TensorBoard events,
checkpoints/, train_returns.json, and eval.json (the held-out evaluation at the end, beside the
mean of the last 100 training episodes). Continue a run with `train.resume=<its run dir>`, or
`train.resume=latest` for the newest run of this arch and seed; it trains on in that dir.
"""

from __future__ import annotations

import sys

from rl_mapping.config import TrainApp
from rl_mapping.run.cli import refuse_early

if __name__ == "__main__":  # before torch and Hydra load: a misspelt key is refused at once
    refuse_early(sys.argv[1:], TrainApp)

from dataclasses import replace
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping.compose import register_schemas, validate
from rl_mapping.config import ConfigError
from rl_mapping.hardware import resolve_device
from rl_mapping.run.cli import (
    existing_run_kept,
    no_dir_left_on_refusal,
    remove_if_empty,
)
from rl_mapping.run.runs import exit_codes, set_threads, train_run
from rl_mapping.runinfo import say


def run_dir_of(app: TrainApp, hydra_dir: Path) -> tuple[TrainApp, Path]:
    """Where the run writes: the new Hydra dir, or the run dir being resumed."""
    resume = app.train.resume
    if resume is False or resume is True:
        return app, hydra_dir
    if resume == "latest":
        runs = [d for d in hydra_dir.parent.iterdir() if (d / "checkpoints").is_dir()]
        if not runs:
            raise ConfigError(
                f"train.resume=latest: no earlier run with checkpoints in {hydra_dir.parent}"
            )
        resume = str(max(runs, key=lambda d: d.name))
    run_dir = Path(resume)
    if not run_dir.is_dir():
        raise ConfigError(f"train.resume={resume!r}: no such run directory (or not a directory)")
    return replace(app, train=replace(app.train, resume=str(run_dir))), run_dir


register_schemas()  # every default lives in rl_mapping/config.py's dataclasses


def check_kernel(app: TrainApp) -> None:
    """RL_MAPPING_KERNEL=fused refused before the run starts when a batch the run steps (its
    training envs, its held-out evaluations) is one the kernel cannot run."""
    from rl_mapping.env import fused

    cfg, drones = app.train, app.env.num_agents
    evals = max(cfg.eval_episodes, cfg.eval_maps if cfg.eval_every else 0)
    rows = max(cfg.num_envs, min(evals, 1000)) * drones  # evaluations batch 1000 maps
    what = "this run's envs (train.num_envs, its evaluations' batches × env.num_agents)"
    fused.check_request(app.env, rows, resolve_device(app.device), what)


def announce(app: TrainApp, run_dir: Path) -> None:
    """The run's budget in one line before it starts (and, for the ResNet on a CPU, that it
    needs a GPU to be practical); the loop adds an estimate after its first updates."""
    cfg = app.train
    batches = -(-cfg.episodes // cfg.num_envs)  # lock-step batches: a last one is whole
    updates = batches * app.env.episode_length // cfg.n_steps
    device = resolve_device(app.device)
    say(
        f"training {app.arch.name} ({app.algo.name}) for {batches * cfg.num_envs:,} episodes "
        f"({batches:,} batches × {cfg.num_envs} env(s)), {updates:,} updates, on {device}; "
        f"run dir {run_dir}"
    )
    if app.arch.name in ("resnet", "resnet32") and device == "cpu":
        say(
            "note: the ResNet trains at ~11 samples/s on a 2-core CPU (the paper's 10k "
            "episodes: days); use a GPU (device=cuda), or fewer train.episodes to try it"
        )


@hydra.main(config_path="conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    hydra_dir = Path(HydraConfig.get().runtime.output_dir)
    with no_dir_left_on_refusal(hydra_dir), exit_codes():
        app, run_dir = run_dir_of(validate(cfg, TrainApp), hydra_dir)
        check_kernel(app)
        set_threads(app.threads)
        announce(app, run_dir)
        train_run(app, run_dir)
        say(f"done: {run_dir} (eval.json, checkpoints/; tensorboard --logdir {run_dir})")
    if run_dir != hydra_dir:  # a resume wrote into its own dir
        remove_if_empty(hydra_dir)


if __name__ == "__main__":
    with existing_run_kept(sys.argv[1:], "train.log"):
        main()
