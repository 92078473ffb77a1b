"""Train an actor-critic: `python train.py arch=resnet` (Hydra; see conf/config.yaml).

Each run gets its own dir, `outputs/train/<arch>/seed<seed>/<date_time>`: TensorBoard events,
checkpoints/, train_returns.json, and eval.json (the held-out evaluation at the end, beside the
mean of the last 100 training episodes). Continue a run with `train.resume=<its run dir>`, or
`train.resume=latest` for the newest run of this arch and seed; it trains on in that dir.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping.config import ConfigError, TrainApp, register_schemas, validate
from rl_mapping.runs import exit_codes, set_threads, train_run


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


@hydra.main(config_path="conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    with exit_codes():
        app, run_dir = run_dir_of(
            validate(cfg, TrainApp), Path(HydraConfig.get().runtime.output_dir)
        )
        set_threads(app.threads)
        train_run(app, run_dir)


if __name__ == "__main__":
    main()
