"""Probes of the two levers of speed round three that the library does not take (docs/
performance.md): how far each could go, measured in one run, one thread, beside today's code.

1. The one-env step. Eager torch pays ~5–10 µs of fixed cost an op, and a step + observation
   at B = 1 is ~45 ops. `fused_step` is the default env's step and observation (local sensor,
   one drone, the two belief channels) written as one pure function of tensors, so that
   torch.compile (inductor's C++ backend) makes one kernel of it; its states and observations
   are checked against the env's bit for bit (its rewards sum the cells' drops in another
   order: equal to ~1e-7). The bench's compiled lever compiles the env's own methods instead.
2. Stacked learners. `stacked_logits` gives S CNN-MLP or MLP nets' logits in one grouped
   convolution or batched matmul a layer (their weights stacked), against S batch-1 forwards;
   `restack` is the copy of the weights that each update would need.

    python -m scripts.speed_probes
"""

from __future__ import annotations

import time
from collections.abc import Callable

import torch
from torch import nn

from rl_mapping.config import ArchConfig, EnvConfig
from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.nets import build
from scripts.bench import env_rate, reference_rate


def fused_step(occupied, logodds, features, was_read, cell, moves, noise, tables, out):
    """The default env's `step` + `observe` (`MappingEnv._advance`, `Observer.window`) as one
    function, the state's tensors updated in place → reward `[1]`. tables: (sensor offsets,
    accuracy, log-odds step, known free, window start, window cells, window offsets)."""
    offsets, accuracy, step, known_free, start, cells_table, window = tables
    target = cell + moves
    blocked = occupied.gather(1, target.view(1, -1)).view(-1)
    new_cell = torch.where(blocked, cell, target)
    cell.copy_(new_cell)
    own = new_cell[:, None]
    cells = own + offsets
    says_occupied = occupied.gather(1, cells) == (noise < accuracy)
    delta = torch.where(says_occupied, step, -step)
    old_entropy = belief.unscale_entropy(features[:, 1].gather(1, cells))
    new = torch.where(cells == own, known_free, logodds.gather(1, cells) + delta)
    logodds.scatter_(1, cells, new)
    new_features = belief.cell_features(new)
    features.scatter_(2, cells[:, None, :].expand_as(new_features), new_features)
    was_read.scatter_(1, cells, True)
    drop = old_entropy - belief.unscale_entropy(new_features[:, 1])
    where = cells_table[start[new_cell][:, None] + window]  # [1, W²] padded cells
    index = where[:, None, :].expand(-1, 2, -1)
    out.view(1, 2, -1).copy_(torch.gather(features, 2, index))
    return drop.sum(1)


def fused_tables(env: MappingEnv) -> tuple[torch.Tensor, ...]:
    """`fused_step`'s tables of a default env."""
    sensor, obs = env.sensor, env.observer
    return (
        env.fixed_tables[0],
        torch.tensor(sensor.accuracy),  # type: ignore[attr-defined]
        torch.tensor(sensor.logodds_step),  # type: ignore[attr-defined]
        env.known_free,
        obs.window_start,
        obs.window_cells,
        obs.window_offsets,
    )


class FusedStep(nn.Module):
    """`fused_step` as a module, for torch.export."""

    def forward(self, *args):
        return fused_step(*args)


def ahead_of_time(example: tuple) -> Callable[..., torch.Tensor]:
    """`fused_step` compiled ahead of time by AOTInductor (torch.export, then one C++ library
    for this machine, ~30 s): a call runs it without torch.compile's guards. `example`: its
    arguments (shapes and dtypes are fixed from them)."""
    import tempfile

    from torch import _inductor

    exported = torch.export.export(FusedStep(), tuple(a.clone() for a in example[:5]) + example[5:])
    folder = tempfile.mkdtemp(prefix="fused_aoti_")
    package = _inductor.aoti_compile_and_package(exported, package_path=f"{folder}/fused.pt2")
    return _inductor.aoti_load_package(package)


def fused_rate(steps: int = 1000, tries: int = 3, aot: bool = False) -> tuple[float, float]:
    """Env-steps/s of the fused kernel at B = 1 (the best of `tries`), after checking it
    against the env over as many steps → (rate, the rewards' largest difference). `aot`:
    compiled ahead of time (`ahead_of_time`) instead of by torch.compile."""
    cfg = EnvConfig(episode_length=steps + 20)
    env, fused = MappingEnv(cfg, 1), MappingEnv(cfg, 1)
    env.reset(seed=0)
    fused.reset(seed=0)
    tables = fused_tables(fused)
    actions = torch.randint(4, (steps + 20, 1), generator=torch.Generator().manual_seed(0))
    out = torch.empty(1, 2, cfg.window, cfg.window)
    out_fused = torch.empty_like(out)
    st = fused.state
    assert st is not None
    if aot:
        moves = fused.move_offsets.index_select(0, actions[0])
        state = (st.occupied, st.logodds, st.features, st.was_read, st.cell)
        compiled = ahead_of_time((*state, moves, st.sensor_noise[:, 0].reshape(1, -1), tables,
                                  out_fused))  # fmt: skip
    else:
        compiled = torch.compile(fused_step, fullgraph=True, dynamic=False)
    reward_error = 0.0
    for t in range(steps + 20):  # the fused kernel against the env, bit for bit
        reward, _ = env.step(actions[t])
        env.observe(out)
        moves = fused.move_offsets.index_select(0, actions[t])
        noise = st.sensor_noise[:, t].reshape(1, -1)
        state = (st.occupied, st.logodds, st.features, st.was_read, st.cell)
        got = compiled(*state, moves, noise, tables, out_fused)
        # states and observations bit for bit; the reward sums its 9 drops in another order
        reward_error = max(reward_error, float((got - reward).abs().max()))
        if not (torch.equal(out, out_fused) and torch.equal(st.logodds, env.logodds)):
            raise AssertionError(f"the fused kernel left the env at step {t}")
    best = 0.0
    for _ in range(tries):
        fused.reset(seed=0)
        st = fused.state
        assert st is not None
        state = (st.occupied, st.logodds, st.features, st.was_read, st.cell)
        start = time.perf_counter()
        for t in range(steps):
            moves = fused.move_offsets.index_select(0, actions[t])
            noise = st.sensor_noise[:, t].reshape(1, -1)
            compiled(*state, moves, noise, tables, out_fused)
        best = max(best, steps / (time.perf_counter() - start))
    return best, reward_error


def one_env(steps: int = 2000) -> dict[str, float]:
    """µs a step + observation at B = 1: eager, the bench's compiled lever, the fused kernel."""
    cpu = torch.device("cpu")
    rate, error = fused_rate(steps)
    aot_rate, aot_error = fused_rate(steps, aot=True)
    return {
        "reference": 1e6 / max(reference_rate(300) or 0.0 for _ in range(3)),
        "eager": 1e6 / max(env_rate(1, cpu, True, steps) for _ in range(3)),
        "compiled_methods": 1e6 / env_rate(1, cpu, True, steps, compiled=True),
        "fused_compiled": 1e6 / rate,
        "fused_ahead_of_time": 1e6 / aot_rate,
        "fused_reward_error": max(error, aot_error),
    }


def stacked_logits(layers, heads, obs: torch.Tensor, S: int) -> torch.Tensor:
    """S nets' logits, learner s on rows s·b … (s+1)·b − 1 of obs `[S·b, C, W, W]`."""
    b = obs.shape[0] // S
    x = obs.view(S, b, *obs.shape[1:]).transpose(0, 1).reshape(b, -1, *obs.shape[2:])
    for module, weight, bias in layers:
        if isinstance(module, nn.Conv2d):  # grouped: learner s owns channel group s
            x = torch.conv2d(x, weight, bias, module.stride, groups=S)
        elif isinstance(module, nn.ReLU):
            x = torch.relu(x)
        elif isinstance(module, nn.Flatten):
            x = x.reshape(b, S, -1).transpose(0, 1)  # [S, b, F]
        else:
            x = torch.baddbmm(bias, x, weight)
    return torch.baddbmm(heads[1], x, heads[0]).reshape(S * b, -1)


def restack(nets):
    """The S nets' weights stacked: conv weights along their output channels, linear ones
    as `[S, in, out]` for a batched matmul."""
    layers = []
    for modules in zip(*(list(net.trunk.children()) for net in nets), strict=True):
        m = modules[0]
        if isinstance(m, nn.Conv2d):
            w = torch.cat([k.weight.contiguous() for k in modules])
            layers.append((m, w, torch.cat([k.bias for k in modules])))
        elif isinstance(m, nn.Linear):
            w = torch.stack([k.weight.t() for k in modules])
            layers.append((m, w, torch.stack([k.bias for k in modules])[:, None, :]))
        else:
            layers.append((m, None, None))
    heads = (
        torch.stack([n.policy.weight.t() for n in nets]),
        torch.stack([n.policy.bias for n in nets])[:, None, :],
    )
    return layers, heads


def timed(fn, calls: int) -> float:
    for _ in range(20):
        fn()
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls * 1e6


@torch.no_grad()
def stacked_row(arch: str, b: int, S: int, calls: int) -> dict[str, float]:
    """µs of S forwards (separate, as the rollout runs them) against one stacked pass."""
    nets = [build(ArchConfig(name=arch), 49, 4) for _ in range(S)]
    obs = torch.randn(S * b, 2, 49, 49)
    parts = [obs[s * b : (s + 1) * b] for s in range(S)]
    layers, heads = restack(nets)
    lone = torch.cat([net(part)[0] for net, part in zip(nets, parts, strict=True)])
    return {
        "separate": timed(
            lambda: [net(part) for net, part in zip(nets, parts, strict=True)], calls
        ),
        "stacked": timed(lambda: stacked_logits(layers, heads, obs, S), calls),
        "restack": timed(lambda: restack(nets), 50),
        "max_logit_difference": float((stacked_logits(layers, heads, obs, S) - lone).abs().max()),
    }


def main() -> None:
    torch.set_num_threads(1)
    device = open("/proc/cpuinfo").read().split("model name")[1].split("\n")[0].strip(": \t")
    print(f"one thread, {device}, torch {torch.__version__}")
    us = one_env()
    error = us.pop("fused_reward_error")
    for name, value in us.items():
        ratio = us["reference"] / value
        print(f"B = 1, {name}: {value:.0f} µs a step (+ observation), {ratio:.2f}× the reference")
    print(f"the fused kernel's states and observations equal the env's; rewards within {error:.1e}")
    for arch, b in (("cnn", 1), ("cnn", 16), ("mlp", 1), ("mlp", 16)):
        row = stacked_row(arch, b, 3, 300)
        print(
            f"3 learners, {arch}, b = {b}: separate {row['separate']:.0f} µs, "
            f"stacked {row['stacked']:.0f} µs ({row['separate'] / row['stacked']:.2f}×), "
            "restacking the weights "
            f"{row['restack']:.0f} µs, logits differ by ≤ {row['max_logit_difference']:.1e}"
        )


if __name__ == "__main__":
    main()
