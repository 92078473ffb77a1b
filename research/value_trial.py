"""A trial for "search with a learned value" (results/beyond/trials.md): the search row's H-move
search, its terminal pull replaced by a value V(b_t, x) learned from the agent's own returns.

V is one fully convolutional net over the whole belief at decision time t: it maps the belief
features, the drone's cell and the time left at the end of the sequences to a value for every
cell x, the expected entropy drop still to come once the drone stands on x H moves later and
the agent acts on as it does. It is trained on the agent's own episodes (the expert-iteration
ensemble acting alone, on a map set no choice or table reads), each sample (b_t, x_{t+H}) with
the return from t+H on as its target, the loss read at x_{t+H} only. One forward a step scores
every sequence's end cell, so the search costs what the row's does.

    python -m research.value_trial collect --ensemble 0 --maps 1000     # logs/value/data0.pt
    python -m research.value_trial fit --ensemble 0                     # logs/value/value0.pt
    python -m research.value_trial grid --ensemble 0 --maps 200 H:β:T:λ …   # validation maps
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import eval_episode
from rl_mapping.experiments.beyond import RECIPE, VALIDATION_SEED
from rl_mapping.learners.acting import Searched, agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.horizon import Horizon
from rl_mapping.policies.planners import passable

OUT = Path("logs/value")
DATA_SEED = 500  # the map set V learns from: no choice and no table reads it
HORIZON = 4
EVERY = 3  # decision times kept per episode: every third step
DETOUR_EVERY = 30
SCALE = 100.0  # V is trained in units of 100 nats


def value_input(features: torch.Tensor, pose: torch.Tensor, time_left: torch.Tensor):
    """features `[B, 2, N, N]`, pose `[B, 2]`, time_left `[B]` (1 − 2(t+H)/T) → `[B, 4, N, N]`."""
    B, _, N, _ = features.shape
    here = torch.zeros(B, 1, N, N, dtype=features.dtype)
    here[torch.arange(B), 0, pose[:, 0], pose[:, 1]] = 1.0
    clock = time_left.to(features.dtype)[:, None, None, None].expand(B, 1, N, N)
    return torch.cat([features, here, clock], 1)


class ValueMap(nn.Module):
    """`[B, 4, N, N]` → `[B, N, N]`: a small U-Net with a global context vector at its bottom."""

    def __init__(self, width: int = 16):
        super().__init__()
        w = width
        self.enc1 = nn.Sequential(nn.Conv2d(4, w, 3, padding=1), nn.ReLU())
        self.enc2 = nn.Sequential(nn.Conv2d(w, 2 * w, 3, stride=2, padding=1), nn.ReLU())
        self.enc3 = nn.Sequential(nn.Conv2d(2 * w, 2 * w, 3, stride=2, padding=1), nn.ReLU())
        self.context = nn.Sequential(nn.Linear(2 * w, 2 * w), nn.ReLU())
        self.dec2 = nn.Sequential(nn.Conv2d(6 * w, 2 * w, 3, padding=1), nn.ReLU())
        self.dec1 = nn.Sequential(nn.Conv2d(3 * w, w, 3, padding=1), nn.ReLU())
        self.head = nn.Conv2d(w, 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        e1 = self.enc1(x)
        e2 = self.enc2(e1)
        e3 = self.enc3(e2)
        g = self.context(e3.mean((2, 3)))[:, :, None, None].expand_as(e3)
        up3 = nn.functional.interpolate(torch.cat([e3, g], 1), size=e2.shape[-2:])
        d2 = self.dec2(torch.cat([up3, e2], 1))
        d1 = self.dec1(torch.cat([nn.functional.interpolate(d2, size=e1.shape[-2:]), e1], 1))
        return self.head(d1)[:, 0]


@torch.no_grad()
def collect(ensemble: int, maps: int, detours: bool) -> None:
    """The ensemble acting alone on `maps` maps of DATA_SEED; every EVERY-th step's belief
    features, the pose then and H steps later, and the return from t+H on."""
    net, _, _ = load_agent(f"models/dart_search_ensemble/seed{ensemble}", RECIPE.env, "cpu")
    cfg, H = RECIPE.env, HORIZON
    T = cfg.episode_length

    def keep(t: int) -> bool:
        return t % EVERY == 0

    env = MappingEnv(cfg, maps)
    env.reset(seed=DATA_SEED + ensemble, episodes=[eval_episode(i) for i in range(maps)])
    act = agent_policy(net)
    # With `detours`, each episode leaves the policy for H random moves every DETOUR_EVERY
    # steps (at an offset of its own): V then sees end cells the policy would not reach.
    gen = torch.Generator().manual_seed(DATA_SEED + ensemble)
    offset = torch.randint(DETOUR_EVERY, (maps,), generator=gen)
    random_moves = torch.randint(4, (T, maps), generator=gen)

    def policy(env: MappingEnv) -> torch.Tensor:
        actions = act(env)
        if not detours:
            return actions
        away = (env.t - offset) % DETOUR_EVERY < H
        return torch.where(away, random_moves[env.t], actions)

    feats, poses, rewards = [], [], []
    start = time.perf_counter()
    for t in range(T + 1):
        poses.append(env.pose.clone())
        if keep(t) and t + H <= T:
            feats.append(env.grid.interior(env.features).to(torch.float16).clone())
        if t == T:
            break
        reward, _ = env.step(policy(env))
        rewards.append(reward.double())
    togo = torch.stack(rewards).flip(0).cumsum(0).flip(0)  # [T, B]: return from t on
    togo = torch.cat([togo, torch.zeros(1, maps, dtype=togo.dtype)])  # 0 after the last step
    times = [t for t in range(T + 1) if keep(t) and t + H <= T]
    data = {
        "features": torch.stack(feats),  # [S, B, 2, N, N] float16
        "times": torch.tensor(times),
        "pose": torch.stack([poses[t] for t in times]),  # [S, B, 2]
        "leaf": torch.stack([poses[t + H] for t in times]),
        "target": torch.stack([togo[t + H] for t in times]).float(),  # [S, B]
        "returns": togo[0].tolist(),
    }
    OUT.mkdir(parents=True, exist_ok=True)
    torch.save(data, OUT / f"data{ensemble}{'d' if detours else ''}.pt")
    print(
        f"ensemble {ensemble}: {maps} maps, mean return {float(togo[0].mean()):.2f}, "
        f"{len(times) * maps:,} samples ({time.perf_counter() - start:.0f} s)"
    )


def fit(ensemble: int, epochs: int, samples: int, tag: str = "", seed: int = 0) -> None:
    """V on the ensemble's data: Adam, the squared error at each sample's end cell; the last
    10% of the maps held out for the error printed each epoch."""
    torch.manual_seed(seed)
    if tag == "pooled":  # the three ensembles' data (no detours) side by side: 3× the maps
        parts = [torch.load(OUT / f"data{e}.pt") for e in range(3)]
        keys = ("features", "pose", "leaf", "target")
        data = {k: torch.cat([p[k] for p in parts], 1) for k in keys}
        data["times"] = parts[0]["times"]
    else:
        data = torch.load(OUT / f"data{ensemble}{tag}.pt")
    S, B = data["target"].shape
    T = RECIPE.env.episode_length
    held = B // 10

    def batch(steps: torch.Tensor, maps: torch.Tensor):
        f = data["features"][steps, maps].float()
        left = 1.0 - 2.0 * (data["times"][steps] + HORIZON).float() / T
        x = value_input(f, data["pose"][steps, maps], left)
        return x, data["leaf"][steps, maps], data["target"][steps, maps] / SCALE

    def loss_of(net, steps, maps):
        x, leaf, target = batch(steps, maps)
        v = net(x)[torch.arange(len(leaf)), leaf[:, 0], leaf[:, 1]]
        return ((v - target) ** 2).mean()

    net = ValueMap()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    train_idx = torch.cartesian_prod(torch.arange(S), torch.arange(B - held))
    test_idx = torch.cartesian_prod(torch.arange(S), torch.arange(B - held, B))
    gen = torch.Generator().manual_seed(seed)
    start = time.perf_counter()
    for epoch in range(epochs):
        order = train_idx[torch.randperm(len(train_idx), generator=gen)[:samples]]
        lr = 1e-3 * (1 - epoch / epochs)
        for group in opt.param_groups:
            group["lr"] = lr
        for i in range(0, len(order), 256):
            chunk = order[i : i + 256]
            loss = loss_of(net, chunk[:, 0], chunk[:, 1])
            opt.zero_grad()
            loss.backward()
            opt.step()
        with torch.no_grad():
            sub = test_idx[:: max(1, len(test_idx) // 20000)]
            err = float(loss_of(net, sub[:, 0], sub[:, 1])) ** 0.5 * SCALE
        seconds = time.perf_counter() - start
        print(f"epoch {epoch + 1}: held-out RMSE {err:.2f} nats ({seconds:.0f} s)", flush=True)
    torch.save(net.state_dict(), OUT / f"value{ensemble}{tag}.pt")


class ValueHorizon(Horizon):
    """`Horizon` whose terminal value is λ·V(b_t, the sequence's end cell) in nats."""

    def __init__(self, value: ValueMap, weight: float, horizon: int):
        super().__init__(horizon, distance_cost=0.0)
        self.value, self.weight = value, weight

    def scores(self, env: MappingEnv) -> torch.Tensor:
        base = super().scores(env)  # expected drop − FAILED_MOVE_COST · failures
        T = env.episode_length
        left = torch.full((env.num_envs,), 1.0 - 2.0 * (env.t + self.horizon) / T)
        x = value_input(env.grid.interior(env.features), env.pose, left)
        with torch.no_grad():
            v = self.value(x) * SCALE  # [B, N, N]
        if env.t + self.horizon > T:
            v = torch.zeros_like(v)
        patch = self.patch(v.double(), env.pose, 0.0)  # [B, S²]
        return base + self.weight * patch.gather(1, self.end_cells(env))

    def end_cells(self, env: MappingEnv) -> torch.Tensor:
        """Each sequence's end cell as a patch index `[B, Q]` (as `scores` plays them)."""
        ok = passable(env.belief_logodds, self.logit, self.bumps.blocked)
        ok_patch = self.patch(ok.to(torch.uint8), env.pose, 0).bool()
        B, Q = env.num_envs, self.sequences.shape[0]
        at = torch.full((B, Q), self.centre, dtype=torch.long)
        for h in range(self.horizon):
            aim = at + self.deltas[:, h]
            at = torch.where(ok_patch.gather(1, aim), aim, at)
        return at


def grid(ensemble: int, maps: int, settings: list[str], folder: str, tag: str = "") -> None:
    net, _, _ = load_agent(f"models/{folder}/seed{ensemble}", RECIPE.env, "cpu")
    value = ValueMap()
    value.load_state_dict(torch.load(OUT / f"value{ensemble}{tag}.pt"))
    value.eval()
    for setting in settings:
        H, beta, T, lam = setting.split(":")
        policy = Searched(net, float(beta), int(H), 0.0, temperature=float(T))
        policy.planner = ValueHorizon(value, float(lam), int(H))
        start = time.perf_counter()
        r = evaluate(policy, RECIPE.env, maps, VALIDATION_SEED, batch_size=maps)
        print(
            f"{folder} {ensemble}{tag} H={H} β={beta} T={T} λ={lam}: {r['mean']:.2f} ± "
            f"{r['std']:.2f}, 10th pct {np.percentile(r['returns'], 10):.1f} "
            f"({time.perf_counter() - start:.0f} s)",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser("collect")
    c.add_argument("--ensemble", type=int, default=0)
    c.add_argument("--maps", type=int, default=1000)
    c.add_argument("--detours", action="store_true")
    f = sub.add_parser("fit")
    f.add_argument("--ensemble", type=int, default=0)
    f.add_argument("--epochs", type=int, default=3)
    f.add_argument("--tag", default="", help="d: the data with detours; pooled: ensembles 0–2's")
    f.add_argument("--samples", type=int, default=100_000, help="drawn anew each epoch")
    g = sub.add_parser("grid")
    g.add_argument("--ensemble", type=int, default=0)
    g.add_argument("--maps", type=int, default=200)
    g.add_argument("--folder", default="dart_search_ensemble")
    g.add_argument("--tag", default="", help="d: the value fitted with detours")
    g.add_argument("settings", nargs="+", help="H:β:T:λ")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if args.command == "collect":
        collect(args.ensemble, args.maps, args.detours)
    elif args.command == "fit":
        fit(args.ensemble, args.epochs, args.samples, args.tag)
    else:
        grid(args.ensemble, args.maps, args.settings, args.folder, args.tag)


if __name__ == "__main__":
    main()
