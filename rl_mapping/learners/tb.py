"""TensorBoard logging for training runs (CleanRL-style tags: charts/…, losses/…)."""

from __future__ import annotations

from pathlib import Path

from torch.utils.tensorboard import SummaryWriter

from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.render import annotated


class Logger:
    def __init__(self, log_dir: str | Path, hyperparameters: dict):
        self.writer = SummaryWriter(str(log_dir))
        rows = "\n".join(f"|{key}|{value}|" for key, value in flatten(hyperparameters).items())
        self.writer.add_text("hyperparameters", f"|param|value|\n|-|-|\n{rows}")

    def scalar(self, tag: str, value: float, step: int) -> None:
        self.writer.add_scalar(tag, value, step)

    def map_image(self, env: MappingEnv, step: int, returned: float) -> None:
        """Env 0's true map beside its belief at the end of its episode, with a title, the
        step, the return and a colour legend (`render.annotated`)."""
        image = annotated(env, f"training episode end, env 0 (env step {step:,})", returned)
        self.writer.add_image("maps/truth_and_belief", image, step, dataformats="HWC")

    def hparams(self, config: dict, metrics: dict[str, float]) -> None:
        """One row of TensorBoard's HPARAMS view: the run's settings and final figures."""
        flat = {k: v for k, v in flatten(config).items() if isinstance(v, int | float | str | bool)}
        self.writer.add_hparams(flat, metrics, run_name=".")

    def close(self) -> None:
        self.writer.close()


def flatten(tree: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out
