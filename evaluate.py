"""Evaluate a policy on held-out maps: `python evaluate.py policy=myopic` (Hydra; see
conf/evaluate.yaml). Prints one summary line and writes eval.json into the run dir;
`render.gif=out.gif render.episode=3` also writes an annotated GIF of held-out map 3."""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping.cli import check_disk, check_overrides, remove_if_empty
from rl_mapping.config import EvalApp, register_schemas, validate
from rl_mapping.runinfo import say
from rl_mapping.runs import eval_run, exit_codes, set_threads

register_schemas()  # every default lives in rl_mapping/config.py's dataclasses


@hydra.main(config_path="conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        with exit_codes():
            app = validate(cfg, EvalApp)
            set_threads(app.threads)
            eval_run(app, run_dir)
            say(f"done: {run_dir / 'eval.json'}")
    except SystemExit as stop:
        if stop.code == 2:  # refused at start-up: leave no empty run dir behind
            remove_if_empty(run_dir)
        raise


if __name__ == "__main__":
    with exit_codes():  # a misspelt key or group option: one line, before Hydra composes
        check_overrides(sys.argv[1:], EvalApp)
        check_disk(sys.argv[1:])
    main()
