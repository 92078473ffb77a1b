"""figures.py: every table's figure, drawn from records alone (rows, runs, curves) into a PNG."""

import json

import numpy as np
import pytest

from rl_mapping.figures import (
    draw_levels,
    figure,
    gaussian_smooth,
    plot_ablations,
    plot_end_game,
    plot_environment,
    plot_learning_curves,
    plot_team_entropy,
    plot_validation_curves,
)

LABELS = {"mlp": "MLP", "cnn": "CNN-MLP", "myopic": "Myopic", "random": "Random"}


def test_a_figure_is_saved_when_its_block_ends_and_closed_if_it_fails(tmp_path):
    import matplotlib.pyplot as plt

    with figure(tmp_path / "a.png", figsize=(2, 2)) as (_, ax):
        ax.plot([0, 1])
    assert (tmp_path / "a.png").stat().st_size > 0
    with pytest.raises(KeyError), figure(tmp_path / "b.png") as (_, ax):
        raise KeyError("a bad row")
    assert not (tmp_path / "b.png").exists() and not plt.get_fignums()


def test_gaussian_smoothing_keeps_constants_and_length():
    y = np.full(30, 5.0)
    assert np.allclose(gaussian_smooth(y, 50), 5.0) and len(gaussian_smooth(y, 50)) == 30
    step = np.r_[np.zeros(200), np.ones(200)]
    smooth = gaussian_smooth(step, 10)
    assert smooth[0] == 0 and smooth[-1] == 1 and 0.4 < smooth[200] < 0.6


def test_learning_curves_draw_the_held_out_points(tmp_path):
    """Training returns smoothed, each recorded held-out evaluation a dot on the same axes."""
    runs = {}
    for arch in ("mlp", "cnn"):
        run_dir = tmp_path / arch
        run_dir.mkdir()
        (run_dir / "train_returns.json").write_text(json.dumps({"returns": list(range(300))}))
        evals = [{"episode": 100, "return": 120.0}, {"episode": 200, "return": 150.0}]
        runs[arch] = [{"run_dir": str(run_dir), "evals": evals}, {"run_dir": str(run_dir)}]
    baselines = {"myopic": {"mean": 251.0}, "random": {"mean": 92.0}}
    plot_learning_curves(runs, baselines, tmp_path / "curves.png", LABELS)
    assert (tmp_path / "curves.png").stat().st_size > 0


def test_each_table_figure_draws_from_a_record_worked_small(tmp_path):
    """Every figure a table draws, from the smallest record of its shape: a PNG with pixels."""
    planners = [
        {"approach": "sweep", "label": "Sweep", "validation_mean": 300.0},
        {"approach": "random", "label": "Random", "validation_mean": 90.0},  # not a level
    ]
    curves = [[{"train_seconds": 60.0 * i, "return": 100.0 + i} for i in range(4)]] * 2
    plot_validation_curves(curves, planners, tmp_path / "v.png", "two seeds")
    removed = {"agent": [0.0, 2.0, 3.0], "sweep": [0.0, 1.0, 4.0]}
    plot_end_game(removed, tmp_path / "e.png", "Sweep", maps=3, seed=1)
    rows = [
        {"variant": v, "seed_means": [m, m + 2], "seed_mean": m + 1, "seed_std": 1.0}
        for v, m in (("base", 200.0), ("no clip", 190.0))
    ]
    plot_ablations(rows, 251.0, tmp_path / "a.png")
    team = {"mlp": [[3.0, 2.0, 1.0], None], "frontier": [[1.0], [1.0]]}  # not drawn: frontier
    plot_team_entropy(team, [1, 2], tmp_path / "t.png", "D drones", LABELS)
    frames = [np.zeros((20, 50, 3), dtype=np.uint8)] * 3
    plot_environment(frames, 2, tmp_path / "env.png")
    c0, c3 = (0x1F, 0x77, 0xB4), (0xD6, 0x27, 0x28)  # matplotlib's first and fourth colours
    for name, colour in (("v", c0), ("e", c3), ("a", c0), ("t", c0), ("env", (0, 255, 0))):
        assert drawn_in(tmp_path / f"{name}.png", colour), name  # the data, not empty axes


def drawn_in(path, rgb, tolerance: int = 8) -> bool:
    """Whether some pixel of the PNG at `path` is the colour `rgb` (0–255 each)."""
    import matplotlib.image

    pixels = (matplotlib.image.imread(path)[..., :3] * 255).astype(int)
    return bool((np.abs(pixels - np.asarray(rgb)).max(-1) <= tolerance).any())


def test_levels_are_one_black_line_a_row_in_its_own_style(tmp_path):
    rows = [{"label": "a", "mean": 1.0}, {"label": "b", "mean": 2.0, "v": 3.0}]
    with figure(tmp_path / "l.png") as (_, ax):
        draw_levels([ax], rows)
        lines = ax.get_lines()
        assert [line.get_ydata()[0] for line in lines] == [1.0, 2.0]
        assert lines[0].get_linestyle() != lines[1].get_linestyle()
        assert {line.get_color() for line in lines} == {"k"}
    with pytest.raises(KeyError), figure(tmp_path / "m.png") as (_, ax):
        draw_levels([ax], rows, "v")  # the first row has no "v"
