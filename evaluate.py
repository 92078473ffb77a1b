"""Evaluate a policy on held-out maps: `python evaluate.py policy=myopic` (Hydra; see
conf/evaluate.yaml). Prints one summary line and writes eval.json into the run dir."""

from __future__ import annotations

import sys
from dataclasses import asdict
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from rl_mapping.a2c import agent_policy
from rl_mapping.baselines import BASELINES
from rl_mapping.checkpoint import CheckpointError
from rl_mapping.config import ConfigError, EvalApp, resolve_device, validate
from rl_mapping.evaluation import evaluate, format_summary, load_agent
from rl_mapping.runinfo import git_revision, write_json


def run(app: EvalApp, run_dir: Path) -> dict:
    device = resolve_device(app.device)
    extra = {}
    if app.policy.name == "checkpoint":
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


@hydra.main(config_path="conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    try:
        run(validate(cfg, EvalApp), Path(HydraConfig.get().runtime.output_dir))
    except (ConfigError, CheckpointError) as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
