"""research/external_planners.py: Trémaux's depth-first exploration as a user's policy file."""

import pytest
import torch

from research.external_planners import Tremaux
from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv


def test_tremaux_stands_on_every_free_cell_of_a_small_maze_and_remembers_its_bumps():
    env = MappingEnv(EnvConfig(map="prims", size=9, episode_length=200), 2)
    env.reset(3)
    policy = Tremaux("fixed", wall_at=3.0)
    policy.reset(env)
    for _ in range(200):
        env.step(policy(env))
    free = [{(r, c) for r in range(9) for c in range(9) if not env.maps[b, r, c]} for b in (0, 1)]
    for b in (0, 1):
        assert policy.visited[b] == free[b]  # a Prim's maze is connected: every free cell
        assert policy.walls[b] and all(env.maps[b, r, c] for r, c in policy.walls[b] if 0 <= r < 9)


def test_the_textbook_threshold_takes_one_noisy_reading_for_a_wall():
    """wall_at=0 (p ≤ ½ free) gives up on corridors a single reading called occupied."""
    scores = {}
    for wall_at in (0.0, 3.0):
        env = MappingEnv(EnvConfig(map="prims"), 4)
        env.reset(1)
        policy, total = Tremaux("fixed", wall_at), torch.zeros(4, dtype=torch.float64)
        policy.reset(env)
        for _ in range(300):
            total += env.step(policy(env))[0].double()
        scores[wall_at] = float(total.mean())
    assert scores[3.0] > scores[0.0] + 50


def test_a_bad_order_is_refused_naming_the_allowed_ones():
    with pytest.raises(ValueError, match="order='dfs' is not allowed: 'fixed' or 'unread'"):
        Tremaux("dfs")


def test_the_committed_comparison_chose_on_validation_and_kept_the_records_rows():
    """results/external_planners.json: each setting's Trémaux options are its validation grid's
    best, and beside it stand its fresh-maps record's rows as recorded (none run again)."""
    from research.external_planners import SETTINGS, page
    from rl_mapping.runinfo import REPO, read_json

    record = read_json(REPO / "results" / "external_planners.json")
    assert list(record["settings"]) == list(SETTINGS)
    for setting, entry in record["settings"].items():
        grid = entry["validation"]["grid"]
        assert entry["chosen"] == max(grid, key=grid.get) and entry["validation"]["eval_seed"] == 1
        table, file = SETTINGS[setting]
        theirs = read_json(REPO / "results" / table / file)["settings"][setting]["rows"]
        mine = [r for r in entry["fresh"]["rows"] if not r["approach"].startswith("tremaux")]
        assert sorted(r["mean"] for r in mine) == sorted(r["mean"] for r in theirs)
    assert page(record) == (REPO / "results" / "external_planners.md").read_text()
