"""Every figure the project's tables draw, each a function of their records (rows, runs,
curves) and a path: the drawing, kept apart from the experiments that compute what is drawn
(rl_mapping.experiments) and from their pages' markdown (rl_mapping.pages). Labels come in as
arguments (conf/table/labels.yaml is read above this layer)."""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np


@contextmanager
def figure(path: Path, dpi: int = 110, **subplots: Any) -> Iterator[tuple[Any, Any]]:
    """(fig, axes) of plt.subplots(**subplots), drawn off-screen; laid out and saved to
    `path` when the block ends."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(**subplots)
    try:
        yield fig, axes
        fig.tight_layout()
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)


STYLES = ("-", "--", "-.", ":", (0, (1, 3)), (0, (5, 5)), (0, (3, 1, 1, 1)), "-")


def draw_levels(axes: Sequence[Any], rows: list[dict], key: str = "mean") -> None:
    """Each row's `key` as a black level on every one of `axes`, a line style a row."""
    for row, style in zip(rows, STYLES, strict=False):
        for ax in axes:
            ax.axhline(row[key], color="k", ls=style, lw=0.8, label=row["label"])


def gaussian_smooth(y: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian-kernel smoothing `[N]` → `[N]` (as the paper's Figure 3), renormalised at the
    edges."""
    if len(y) == 0:
        return y
    radius = int(3 * sigma)
    x = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (x / sigma) ** 2)
    window = slice(radius, radius + len(y))  # "full" convolution, centred back onto y
    num = np.convolve(y, kernel)[window]
    den = np.convolve(np.ones_like(y), kernel)[window]
    return num / den


def plot_learning_curves(
    runs: dict[str, list[dict]], baselines: dict, path: Path, labels: dict[str, str]
) -> None:
    """Table 1's training returns by architecture (smoothed, each seed's train_returns.json)
    and their held-out evaluations, with myopic and random as levels."""
    with figure(path, dpi=120, figsize=(7, 4.2)) as (fig, ax):
        for arch, arch_runs in runs.items():
            color = {"resnet": "C0", "cnn": "C1", "mlp": "C2"}[arch]
            for i, run in enumerate(arch_runs):
                returns = json.loads((Path(run["run_dir"]) / "train_returns.json").read_text())
                y = np.asarray(returns["returns"], dtype=float)
                label = labels[arch] if i == 0 else None
                ax.plot(
                    np.arange(1, len(y) + 1),
                    gaussian_smooth(y, 50),
                    label=label,
                    color=color,
                    alpha=0.9,
                )
                evals = run.get("evals") or []  # the held-out curve (train.eval_every), if any
                held_out = f"{labels[arch]}, held-out evaluations" if evals and i == 0 else None
                x, y_eval = [e["episode"] for e in evals], [e["return"] for e in evals]
                ax.plot(x, y_eval, "o", color=color, ms=3.5, mec="k", mew=0.4, label=held_out)
        for name, style in (("myopic", "--"), ("random", ":")):
            mean, label = baselines[name]["mean"], f"{labels[name]} (held-out mean)"
            ax.axhline(mean, color="k", ls=style, lw=1, label=label)
        ax.set_xlabel("training episode")
        ax.set_ylabel("episode return (entropy drop, nats)")
        ax.set_title("Training returns (smoothed, σ = 50 episodes); dots: held-out evaluations")
        ax.legend(loc="lower right", fontsize=8)
        ax.grid(alpha=0.3)


def plot_environment(frames: list[np.ndarray], step: int, path: Path) -> None:
    """The true map beside the belief after `step` steps, from a rollout's frames."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LinearSegmentedColormap

    img = frames[step]
    half = (img.shape[1] - 10) // 2
    with figure(path, figsize=(8, 4.2), ncols=2) as (fig, axes):
        axes[0].imshow(img[:, :half])
        axes[0].set_title("true map (buildings gray, drone pink)")
        axes[1].imshow(img[:, -half:])
        axes[1].set_title(f"belief after {step} steps")
        for ax in axes:
            ax.set_xticks([])
            ax.set_yticks([])
        # the belief's colours: probability p drawn as green = p (black: known free)
        greens = LinearSegmentedColormap.from_list("belief", [(0, 0, 0), (0, 1, 0)])
        bar = fig.colorbar(ScalarMappable(cmap=greens), ax=axes[1], fraction=0.046, pad=0.04)
        bar.set_label("occupancy probability (0.5: unknown)")


def plot_validation_curves(
    curves: list[list[dict]], planners: list[dict], path: Path, title: str
) -> None:
    """Each seed's validation curve (its evaluations, `{"train_seconds", "return"}`) against
    training wall-clock, with the planners' validation means as levels."""
    with figure(path, figsize=(7, 4)) as (fig, ax):
        for i, evals in enumerate(curves):
            x = [e["train_seconds"] / 60 for e in evals]
            ax.plot(x, [e["return"] for e in evals], "o-", color=f"C{i}", label=f"seed {i}")
        levels = [p for p in planners if p["approach"] != "random" and "validation_mean" in p]
        draw_levels([ax], levels, "validation_mean")
        ax.set_xlabel("training wall-clock (min, evaluations excluded)")
        ax.set_ylabel("validation return (nats)")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=5.5, loc="lower right")
        ax.grid(alpha=0.3)


def plot_end_game(removed: dict[str, list[float]], path: Path, planner: str, maps: int, seed: int):
    """Entropy removed by step t, the agent and the best planner on the same maps (top), and
    the agent minus the planner (bottom: where it gains and where it gives back)."""
    (name, agent_removed), (_, hand_removed) = removed.items()
    agent, hand = np.asarray(agent_removed), np.asarray(hand_removed)
    with figure(path, figsize=(7, 6), nrows=2, sharex=True) as (fig, (top, bottom)):
        top.plot(agent, color="C3", label=f"learned ({name})")
        top.plot(hand, color="k", label=planner)
        top.set_ylabel("entropy removed by step t (nats)")
        top.legend(fontsize=7, loc="lower right")
        bottom.plot(agent - hand, color="C3")
        bottom.axhline(0, color="k", lw=0.8)
        bottom.set_ylabel("learned − planner (nats)")
        bottom.set_xlabel("step t")
        top.set_title(f"End game on {maps} validation maps (eval.seed {seed})", fontsize=9)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)


def plot_beyond_curves(runs: list[dict], rows: list[dict], path: Path) -> None:
    """Each student's 200-map held-out curve against training wall-clock and episodes, with
    the ensemble's 1000-map mean (red) and every planner's (black) as levels (PROFILE=beyond)."""
    with figure(path, figsize=(10, 4), ncols=2, sharey=True) as (fig, axes):
        for i, run in enumerate(runs):
            evals = run["evals"]
            for ax, key in zip(axes, ("train_seconds", "episode"), strict=True):
                x = [e[key] / (60 if key == "train_seconds" else 1) for e in evals]
                ax.plot(x, [e["return"] for e in evals], "o-", color=f"C{i}", label=f"seed {i}")
        draw_levels(axes, [r for r in rows if r["signal"] == "hand-made" and "mean" in r])
        for r in rows:
            if r["approach"] == "dart_ensemble":
                for ax in axes:
                    ax.axhline(r["mean"], color="C3", lw=1.5, label=r["label"] + ", 1000 maps")
        axes[0].set_xlabel("training wall-clock (min, evaluations excluded)")
        axes[1].set_xlabel("training episodes")
        axes[0].set_ylabel("held-out return (200 maps, nats)")
        axes[1].legend(fontsize=6, loc="lower right")
        fig.suptitle(
            "DART students (carry-on sweep, egocentric net): held-out return during training"
        )
        for ax in axes:
            ax.grid(alpha=0.3)


def plot_ablations(rows: list[dict], myopic: float, path: Path) -> None:
    """Each ablation's seed means (dots) and their mean ± std, the base and myopic as levels."""
    with figure(path, figsize=(8, 3.8)) as (fig, ax):
        for i, r in enumerate(rows):
            ax.scatter([i] * len(r["seed_means"]), r["seed_means"], color="C0", s=18, zorder=3)
            ax.errorbar(i, r["seed_mean"], yerr=r["seed_std"], fmt="_", color="k", ms=18, capsize=4)
        ax.axhline(rows[0]["seed_mean"], color="C0", lw=0.8, ls="--", label="base (mean of seeds)")
        ax.axhline(myopic, color="k", lw=0.8, ls=":", label="myopic")
        ax.set_xticks(range(len(rows)), [r["variant"] for r in rows], rotation=25, fontsize=8)
        ax.set_ylabel("held-out return (nats)")
        ax.set_title("A2C ablations: each dot a training seed (1000 held-out maps), bar ± std")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)


def plot_team_entropy(
    curves: dict[str, list[list[float] | None]],
    counts: list[int],
    path: Path,
    title: str,
    labels: dict[str, str],
) -> None:
    """The shared belief's mean entropy against the step, an approach's line a D (the MLP,
    myopic, the carry-on sweep and random; the table has the rest)."""
    styles = {"mlp": "-", "myopic": "--", "sweep_carry_on": "-.", "random": ":"}
    with figure(path, dpi=120, figsize=(9.5, 4.2)) as (fig, ax):
        for name, per_count in curves.items():
            if name not in styles:
                continue
            for i, (d, curve) in enumerate(zip(counts, per_count, strict=True)):
                if curve is not None:
                    ax.plot(curve, ls=styles[name], color=f"C{i}", lw=1.4,
                            label=f"{labels.get(name, name)}, D = {d}")  # fmt: skip
        ax.set_xlabel("step (per drone)")
        ax.set_ylabel("mean belief entropy (nats)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
