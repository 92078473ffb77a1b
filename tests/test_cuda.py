"""The GPU path: runs where CUDA exists (scripts/gpu_check.sh), skips here."""

import pytest
import torch

from rl_mapping.config import ArchConfig, EnvConfig, TrainApp
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.acting import act
from rl_mapping.learners.learner import make_net
from rl_mapping.policies.registry import make_policy

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")


@pytest.mark.parametrize(
    "cfg",
    [EnvConfig(), EnvConfig(sensor="range", num_actions=6), EnvConfig(num_agents=4)],
    ids=["paper", "range-sensor", "4-drones"],
)
def test_step_observe_and_policies_make_no_host_sync(cfg):
    env = MappingEnv(cfg, 256, "cuda")
    env.reset(seed=0)
    net = make_net(TrainApp(env=cfg, arch=ArchConfig(name="cnn")), "cuda")
    out = torch.empty(env.rows, env.channels, 49, 49, device="cuda")
    policies = ["myopic", "random", *(["infogain"] if cfg.sensor == "local" else [])]
    torch.cuda.set_sync_debug_mode("error")
    try:
        with torch.no_grad():
            for _ in range(10):
                for name in policies:
                    env.step(make_policy(name)(env))
                env.step(act(net, env.observe(out), env.action_noise()))
    finally:
        torch.cuda.set_sync_debug_mode(0)


def test_cuda_matches_cpu():
    cfg = EnvConfig(episode_length=50)
    cpu, gpu = MappingEnv(cfg, 64), MappingEnv(cfg, 64, "cuda")
    cpu.reset(seed=4)
    gpu.reset(seed=4)
    for _ in range(50):
        a = make_policy("myopic")(cpu)
        assert torch.equal(a, make_policy("myopic")(gpu).cpu())
        r_cpu, _ = cpu.step(a)
        r_gpu, _ = gpu.step(a.cuda())
        assert torch.allclose(r_cpu, r_gpu.cpu(), atol=1e-4)
    assert torch.allclose(cpu.observe(), gpu.observe().cpu(), atol=1e-6)
