"""Train an actor-critic with A2C: `python train.py arch=resnet` (Hydra; see conf/config.yaml).

Writes into the run dir: TensorBoard events, checkpoints/, train_returns.json, and eval.json
(the held-out evaluation at the end, beside the mean of the last 100 training episodes).
"""

from __future__ import annotations

import sys
from dataclasses import asdict
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping import checkpoint
from rl_mapping.a2c import NonFiniteError, agent_policy, train
from rl_mapping.config import ConfigError, TrainApp, resolve_device, validate
from rl_mapping.evaluation import evaluate, format_summary
from rl_mapping.runinfo import git_revision, write_json
from rl_mapping.tb import Logger


def run(app: TrainApp, run_dir: Path) -> dict:
    if not app.train.resume and checkpoint.candidates(run_dir):
        raise ConfigError(
            f"run dir {run_dir} already has checkpoints: pass train.resume=true to continue "
            "it, or hydra.run.dir=<another dir> for a new run"
        )
    logger = Logger(run_dir, asdict(app))
    try:
        result = train(app, run_dir, logger)
    finally:
        logger.close()
    net = result.pop("net")
    summary = {"policy": app.arch.name, **result, "config": asdict(app), "git": git_revision()}
    if app.train.eval_episodes:
        net.eval()
        device = resolve_device(app.device)
        held_out = evaluate(
            agent_policy(net),
            app.env,
            app.train.eval_episodes,
            device=device,
            progress=app.train.progress,
            desc="held-out eval",
        )
        summary.update(held_out)
        print(format_summary(app.arch.name, held_out))
    print(
        f"{app.arch.name}: last 100 training episodes {result['last100_mean']:.2f} ± "
        f"{result['last100_std']:.2f}; {result['episodes']} episodes in "
        f"{result['train_seconds']:.0f} s ({result['samples_per_second']:.0f} samples/s)"
    )
    write_json(run_dir / "eval.json", summary)
    return summary


@hydra.main(config_path="conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    try:
        app = validate(cfg, TrainApp)
        run(app, Path(HydraConfig.get().runtime.output_dir))
    except (ConfigError, checkpoint.CheckpointError) as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    except NonFiniteError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(3)
    except KeyboardInterrupt as err:
        print(f"interrupted: {err}", file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    main()
