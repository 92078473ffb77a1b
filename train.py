"""Train an actor-critic with A2C: `python train.py arch=resnet` (Hydra; see conf/config.yaml).

Writes into the run dir: TensorBoard events, checkpoints/, train_returns.json, and eval.json
(the held-out evaluation at the end, beside the mean of the last 100 training episodes).
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping.config import TrainApp, validate
from rl_mapping.runs import exit_codes, train_run


@hydra.main(config_path="conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    with exit_codes():
        train_run(validate(cfg, TrainApp), Path(HydraConfig.get().runtime.output_dir))


if __name__ == "__main__":
    main()
