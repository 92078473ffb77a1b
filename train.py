"""Train an actor-critic with A2C: `python train.py arch=resnet` (Hydra; see conf/config.yaml).

Writes into the run dir: TensorBoard events, checkpoints/, train_returns.json, and eval.json
(the held-out evaluation at the end, beside the mean of the last 100 training episodes).
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping.a2c import NonFiniteError
from rl_mapping.checkpoint import CheckpointError
from rl_mapping.config import ConfigError, TrainApp, validate
from rl_mapping.runs import train_run


@hydra.main(config_path="conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    try:
        train_run(validate(cfg, TrainApp), Path(HydraConfig.get().runtime.output_dir))
    except (ConfigError, CheckpointError) as err:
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
