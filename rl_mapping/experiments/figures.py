"""The figures of `make reproduce-table`, drawn from the runs' JSON: training curves (smoothed
as the paper's Figure 3), a map beside its belief, and PROFILE=beyond's held-out curves."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rl_mapping.experiments.tables import LABELS


def gaussian_smooth(y: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian-kernel smoothing (as the paper's Figure 3), renormalised at the edges."""
    if len(y) == 0:
        return y
    radius = int(3 * sigma)
    x = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (x / sigma) ** 2)
    window = slice(radius, radius + len(y))  # "full" convolution, centred back onto y
    num = np.convolve(y, kernel)[window]
    den = np.convolve(np.ones_like(y), kernel)[window]
    return num / den


def plot_learning_curves(runs: dict[str, list[dict]], baselines: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for arch, arch_runs in runs.items():
        for i, run in enumerate(arch_runs):
            returns = json.loads((Path(run["run_dir"]) / "train_returns.json").read_text())
            y = np.asarray(returns["returns"], dtype=float)
            label = LABELS[arch] if i == 0 else None
            color = {"resnet": "C0", "cnn": "C1", "mlp": "C2"}[arch]
            ax.plot(
                np.arange(1, len(y) + 1),
                gaussian_smooth(y, 50),
                label=label,
                color=color,
                alpha=0.9,
            )
            evals = run.get("evals") or []  # the held-out curve (train.eval_every), if recorded
            ax.plot(
                [e["episode"] for e in evals],
                [e["return"] for e in evals],
                "o",
                color=color,
                ms=3.5,
                mec="k",
                mew=0.4,
                label=f"{LABELS[arch]}, held-out evaluations" if evals and i == 0 else None,
            )
    for name, style in (("myopic", "--"), ("random", ":")):
        ax.axhline(
            baselines[name]["mean"],
            color="k",
            ls=style,
            lw=1,
            label=f"{LABELS[name]} (held-out mean)",
        )
    ax.set_xlabel("training episode")
    ax.set_ylabel("episode return (entropy drop, nats)")
    ax.set_title("Training returns (smoothed, σ = 50 episodes); dots: held-out evaluations")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_environment(frames: list[np.ndarray], step: int, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img = frames[step]
    half = (img.shape[1] - 10) // 2
    fig, axes = plt.subplots(1, 2, figsize=(8, 4.2))
    axes[0].imshow(img[:, :half])
    axes[0].set_title("true map (buildings gray, drone pink)")
    axes[1].imshow(img[:, -half:])
    axes[1].set_title(f"belief after {step} steps")
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    # the belief's colours: probability p drawn as green = p (black: known free)
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LinearSegmentedColormap

    greens = LinearSegmentedColormap.from_list("belief", [(0, 0, 0), (0, 1, 0)])
    bar = fig.colorbar(ScalarMappable(cmap=greens), ax=axes[1], fraction=0.046, pad=0.04)
    bar.set_label("occupancy probability (0.5: unknown)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_beyond_curves(runs: list[dict], rows: list[dict], path: Path) -> None:
    """Each student's 200-map held-out curve against training wall-clock and episodes, with
    the ensemble's 1000-map mean (red) and every planner's (black) as levels (PROFILE=beyond)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for i, run in enumerate(runs):
        evals = run["evals"]
        for ax, key in zip(axes, ("train_seconds", "episode"), strict=True):
            x = [e[key] / (60 if key == "train_seconds" else 1) for e in evals]
            ax.plot(x, [e["return"] for e in evals], "o-", color=f"C{i}", label=f"seed {i}")
    styles = ("-", "--", "-.", ":", (0, (1, 3)), (0, (5, 5)), (0, (3, 1, 1, 1)), "-")
    planners = [r for r in rows if r["signal"] == "hand-made" and "mean" in r]
    for r, style in zip(planners, styles, strict=False):
        for ax in axes:
            ax.axhline(r["mean"], color="k", ls=style, lw=0.8, label=r["label"])
    for r in rows:
        if r["approach"] == "dart_ensemble":
            for ax in axes:
                ax.axhline(r["mean"], color="C3", lw=1.5, label=r["label"] + ", 1000 maps")
    axes[0].set_xlabel("training wall-clock (min, evaluations excluded)")
    axes[1].set_xlabel("training episodes")
    axes[0].set_ylabel("held-out return (200 maps, nats)")
    axes[1].legend(fontsize=6, loc="lower right")
    fig.suptitle("DART students (carry-on sweep, egocentric net): held-out return during training")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_end_game(removed: dict[str, list[float]], path: Path, planner: str, maps: int, seed: int):
    """Entropy removed by step t, the agent and the best planner on the same maps (top), and
    the agent minus the planner (bottom: where it gains and where it gives back)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (name, agent_removed), (_, hand_removed) = removed.items()
    agent, hand = np.asarray(agent_removed), np.asarray(hand_removed)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
