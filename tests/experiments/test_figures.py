"""The figures' pure functions (no training, no subprocess)."""

import json

import numpy as np

from rl_mapping.experiments.figures import gaussian_smooth


def test_gaussian_smoothing_keeps_constants_and_length():
    y = np.full(30, 5.0)
    assert np.allclose(gaussian_smooth(y, 50), 5.0) and len(gaussian_smooth(y, 50)) == 30
    step = np.r_[np.zeros(200), np.ones(200)]
    smooth = gaussian_smooth(step, 10)
    assert smooth[0] == 0 and smooth[-1] == 1 and 0.4 < smooth[200] < 0.6


def test_learning_curves_draw_the_held_out_points(tmp_path):
    """Training returns smoothed, each recorded held-out evaluation a dot on the same axes."""
    from rl_mapping.experiments.figures import plot_learning_curves

    runs = {}
    for arch in ("mlp", "cnn"):
        run_dir = tmp_path / arch
        run_dir.mkdir()
        (run_dir / "train_returns.json").write_text(json.dumps({"returns": list(range(300))}))
        evals = [{"episode": 100, "return": 120.0}, {"episode": 200, "return": 150.0}]
        runs[arch] = [{"run_dir": str(run_dir), "evals": evals}, {"run_dir": str(run_dir)}]
    baselines = {"myopic": {"mean": 251.0}, "random": {"mean": 92.0}}
    plot_learning_curves(runs, baselines, tmp_path / "curves.png")
    assert (tmp_path / "curves.png").stat().st_size > 0
