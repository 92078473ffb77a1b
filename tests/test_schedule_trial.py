"""scripts/schedule_trial.py: a constant schedule is the search row's agent, the end of the
episode truncates the horizon, and bad settings are named."""

import pytest
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.acting import Searched
from rl_mapping.policies.horizon import WORTH_NATS
from scripts import schedule_trial


def stand_in_net(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Logits that depend on the observation: the first four cells of the window, ×3."""
    return 3 * obs.flatten(1)[:, :4], obs.new_zeros(len(obs))


def rollout(policy, steps: int) -> list[torch.Tensor]:
    env = MappingEnv(EnvConfig(), 3)
    env.reset(seed=5)
    policy.reset(env)
    actions = []
    for _ in range(steps):
        actions.append(policy(env))
        env.step(actions[-1])
    return actions


def test_a_constant_schedule_acts_as_the_search_row():
    row = rollout(Searched(stand_in_net, 2.0, 4, 0.3), 40)
    scheduled = rollout(schedule_trial.Scheduled(stand_in_net, [(0, 2.0)]), 40)
    assert all(torch.equal(a, b) for a, b in zip(row, scheduled, strict=True))


def test_beta_follows_the_knots_and_the_late_pull_aims_lower():
    env = MappingEnv(EnvConfig(), 1)
    env.reset(seed=0)
    policy = schedule_trial.Scheduled(stand_in_net, [(0, 1.0), (300, 4.0)], 200, 0.15, True)
    policy.reset(env)
    for t, beta, horizon, worth in [(0, 1.0, 4, WORTH_NATS), (200, 3.0, 4, 0.15),
                                    (297, 3.97, 3, 0.15), (299, 3.99, 1, 0.15)]:  # fmt: skip
        env.t = t
        assert policy.weight_at(env) == pytest.approx(beta)
        planner = policy.planner.active(env)
        assert (planner.horizon, planner.worth_nats) == (horizon, worth)


@pytest.mark.parametrize(
    "bad", ["0:1,300:4|200|0.15", "300:4,0:1|200|0.15|1", "0:1:2|0|0.3|0", "0:1|0|0.3|0|far"]
)
def test_a_bad_setting_is_named(bad):
    with pytest.raises(ValueError, match="expected"):
        schedule_trial.parse(bad)


def test_parse_reads_the_knots_and_the_pull():
    assert schedule_trial.parse("0:1,300:4|200|0.15|1") == (
        [(0, 1), (300, 4)],
        200,
        0.15,
        True,
        "nearest",
    )
    assert schedule_trial.parse("0:2|300|0.3|0|richest")[4] == "richest"


def test_the_phases_count_steps_onto_cells_stood_on_and_failed_moves():
    cfg = EnvConfig(episode_length=50)
    down = schedule_trial.phases(lambda env: torch.zeros(env.rows, dtype=torch.long), cfg, 4)
    assert down.shape == (1, 3) and down[0, 0] == 0  # always down: never back on a cell
    assert 0 < down[0, 1] < 1  # the map's edge (or a building) stops it: failed moves

    def back_and_forth(env):  # down, up, down, …: from the third step on, onto cells stood on
        return torch.full((env.rows,), env.t % 2, dtype=torch.long)

    shuttle = schedule_trial.phases(back_and_forth, cfg, 4)
    assert shuttle[0, 0] + shuttle[0, 1] >= 48 / 50 - 1e-9
