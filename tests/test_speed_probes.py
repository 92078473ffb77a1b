"""scripts/speed_probes.py: the probes compute what the library does."""

import pytest
import torch

from rl_mapping.config import ArchConfig, EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.nets import build
from scripts import speed_probes


def test_the_fused_step_is_the_env_step_and_observation_bit_for_bit():
    env, fused = MappingEnv(EnvConfig(), 1), MappingEnv(EnvConfig(), 1)
    env.reset(seed=4)
    fused.reset(seed=4)
    st, tables = fused.state, speed_probes.fused_tables(fused)
    actions = torch.randint(4, (60, 1), generator=torch.Generator().manual_seed(1))
    out, mine = torch.empty(1, 2, 49, 49), torch.empty(1, 2, 49, 49)
    for t in range(60):  # eager: the same ops, so the same bits (compiled, the reward's sum
        reward, _ = env.step(actions[t])  # order may differ: the probe itself checks that)
        env.observe(out)
        moves = fused.move_offsets.index_select(0, actions[t])
        state = (st.occupied, st.logodds, st.features, st.was_read, st.cell)
        noise = st.sensor_noise[:, t].reshape(1, -1)
        got = speed_probes.fused_step(*state, moves, noise, tables, mine)
        assert torch.equal(got, reward) and torch.equal(out, mine)
        assert torch.equal(st.logodds, env.logodds) and torch.equal(st.cell, env.cell)


def test_stacked_logits_are_each_nets_own():
    for arch in ("cnn", "mlp"):
        nets = [build(ArchConfig(name=arch), 49, 4) for _ in range(3)]
        obs = torch.randn(6, 2, 49, 49)
        layers, heads = speed_probes.restack(nets)
        with torch.no_grad():
            lone = torch.cat([net(obs[2 * s : 2 * s + 2])[0] for s, net in enumerate(nets)])
            stacked = speed_probes.stacked_logits(layers, heads, obs, 3)
        torch.testing.assert_close(stacked, lone, rtol=1e-5, atol=1e-5)
        assert not torch.equal(lone[:2], lone[2:4])  # three nets, not one


@pytest.mark.slow  # AOTInductor builds a C++ library: ~30 s
def test_the_ahead_of_time_kernel_matches_the_env_bit_for_bit():
    rate, reward_error = speed_probes.fused_rate(steps=30, tries=1, aot=True)  # checks as it goes
    assert rate > 0 and reward_error < 1e-5
