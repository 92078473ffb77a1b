"""Evaluate a policy on held-out maps: `python evaluate.py policy=myopic` (Hydra; see
conf/evaluate.yaml). Prints one summary line and writes eval.json into the run dir;
`render.gif=out.gif render.episode=3` also writes an annotated GIF of held-out map 3."""

from __future__ import annotations

import sys

from rl_mapping.eval_config import EvalApp
from rl_mapping.run.cli import refuse_early

if __name__ == "__main__":  # before torch and Hydra load: a misspelt key is refused at once
    refuse_early(sys.argv[1:], EvalApp)

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping.compose import register_schemas, validate
from rl_mapping.run.cli import (
    existing_run_kept,
    no_dir_left_on_refusal,
)
from rl_mapping.run.runs import eval_run, exit_codes, set_threads
from rl_mapping.runinfo import say

register_schemas()  # every default lives in rl_mapping/config.py's dataclasses


@hydra.main(config_path="conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    with no_dir_left_on_refusal(run_dir), exit_codes():
        app = validate(cfg, EvalApp)
        set_threads(app.threads)
        eval_run(app, run_dir)
        say(f"done: {run_dir / 'eval.json'}")


if __name__ == "__main__":
    with existing_run_kept(sys.argv[1:], "evaluate.log"):
        main()
