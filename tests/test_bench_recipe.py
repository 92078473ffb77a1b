"""scripts/bench_recipe.py: the reward recipe's FLOPs a sample by hand, and its page lines."""

import pytest

from rl_mapping.run.recipes import recipe
from scripts.bench_page import recipe_lines
from scripts.bench_recipe import flops_per_sample


def test_the_recipes_flops_a_sample_by_hand():
    # 5 channels × (15² + 7²) = 1,370 inputs → 256 → 256 → 4 logits and 1 value
    macs = 1370 * 256 + 256 * 256 + 256 * 4 + 256 * 1
    # the acting forward, the no-grad pass over 21 observations of a 20-step rollout, and 4
    # epochs of forward + backward (3 forwards' worth)
    passes = 1 + 21 / 20 + 3 * 4
    assert flops_per_sample(recipe("ppo_reward")) == pytest.approx(passes * 2 * macs)
    multiscale = recipe("ppo_reward", "env.observation=multiscale")
    assert flops_per_sample(multiscale) == flops_per_sample(recipe("ppo_reward"))  # same net
    kept = recipe("ppo_reward", "env.observation=multiscale", "algo.rollout_values=true")
    assert flops_per_sample(kept) == pytest.approx((1 + 1 / 20 + 12) * 2 * macs)  # no pass
    v2_macs = 5 * (225 + 225 + 49) * 256 + 256 * 256 + 256 * 5
    assert flops_per_sample(recipe("ppo_reward_v2")) == pytest.approx(
        (1 + 61 / 60 + 12) * 2 * v2_macs
    )


def test_the_page_says_each_path_against_todays_and_its_floor():
    rates = {"full": 100.0, "fast": 170.0, "fast_bf16": 250.0, "v2": 90.0, "v2_bf16": 120.0}
    section = {
        "samples_per_second": rates,
        "floor_fraction": {"full": 0.4, "fast": 0.72, "v2": 0.61},
        "matmul_flops_one_thread": 75e9,
        "floor_samples_per_second": 236.0,
        "side_by_side_fast_samples_per_second": [160.0, 158.0],
        "measured": {"date": "d", "device": "cpu", "git": "abc"},
    }
    text = "\n".join(recipe_lines(section))
    assert "| 170 | 1.70× | 72% |" in text and "| 250 | 2.50× |  |" in text
    assert "160 and 158 samples/s" in text and recipe_lines(None) == []
