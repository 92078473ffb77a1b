"""Evaluate a policy on held-out maps: `python evaluate.py policy=myopic` (Hydra; see
conf/evaluate.yaml). Prints one summary line and writes eval.json into the run dir;
`render.gif=out.gif render.episode=3` also writes an annotated GIF of held-out map 3."""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping.config import EvalApp, register_schemas, validate
from rl_mapping.runs import eval_run, exit_codes, set_threads

register_schemas()  # every default lives in rl_mapping/config.py's dataclasses


@hydra.main(config_path="conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    with exit_codes():
        app = validate(cfg, EvalApp)
        set_threads(app.threads)
        eval_run(app, Path(HydraConfig.get().runtime.output_dir))


if __name__ == "__main__":
    main()
