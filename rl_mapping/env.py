"""MappingEnv: B Disaster Mapping episodes held as tensors on one device, stepped in lock-step.

The map is stored padded by a border of `pad` cells (at least the sensor's reach) that stand
for the outside: occupied, and known occupied in the belief (log-odds +inf). A move into the
border is blocked like a move into a building, and a reading of a border cell changes nothing
(inf ± L = inf), so `step` needs no bounds checks. State (a plain record of tensors, grids of
side P = N + 2·pad flattened to P² cells):
    occupied  [B, P²] bool       the true maps
    logodds   [B, P²] float32    the belief (paper eq. 1), -inf for known-free cells
    features  [B, 2, P²]         scaled probability and entropy of each cell, kept in step
                                 with `logodds`, so `observe` only has to centre them
    was_read  [B, P²] bool       cells read at least once (coverage)
    cell      [B] long           the robot's cell (flat padded index); `pose` gives (row, col)
    t         int                steps taken this episode, the same for every env

`step` touches only the cells the sensor read: the reward is the entropy those cells lost, so
no pass over the whole grid is needed. It has no Python loop over envs or cells and no host
sync, so it runs unchanged on a GPU.
"""

from __future__ import annotations

import secrets
from collections.abc import Sequence

import torch

from rl_mapping import belief
from rl_mapping.config import EnvConfig
from rl_mapping.maps import PRIORS, START_ON_FREE
from rl_mapping.seeding import SEED_RANGE, episode_seed
from rl_mapping.sensors import SENSORS

# Action order of the released code: 0 = down, 1 = up, 2 = right, 3 = left (row, col deltas);
# actions 4 and 5 (the released code's ±30° turns) stay put and read again.
MOVES = ((1, 0), (-1, 0), (0, 1), (0, -1), (0, 0), (0, 0))


class MappingEnv:
    def __init__(self, cfg: EnvConfig, num_envs: int, device: str | torch.device = "cpu"):
        if num_envs < 1:
            raise ValueError(f"num_envs={num_envs} is not allowed: an integer >= 1")
        self.cfg = cfg
        self.num_envs = num_envs
        self.device = torch.device(device)
        self.size = N = cfg.size
        self.num_actions = cfg.num_actions
        self.episode_length = cfg.episode_length
        self.sensor = SENSORS[cfg.sensor](cfg)
        self.prior = PRIORS[cfg.map]
        self.start_on_free = cfg.map in START_ON_FREE
        self.pad = max(1, self.sensor.reach)
        self.side = P = N + 2 * self.pad

        def flat(offsets: torch.Tensor) -> torch.Tensor:  # (row, col) offsets → flat offsets
            return (offsets[:, 0] * P + offsets[:, 1]).to(self.device)

        self.moves = torch.tensor(MOVES[: cfg.num_actions], device=self.device)  # [A, 2]
        self.move_offsets = flat(self.moves)
        self.sensor_offsets = flat(self.sensor.offsets)
        rows = torch.arange(N, device=self.device) + self.pad
        self.interior = (rows[:, None] * P + rows[None, :]).reshape(-1)  # [N²] padded indices
        self.seed: int | None = None
        self.episodes: torch.Tensor | None = None  # [B] episode ids of the current batch
        self.t = 0

    # ------------------------------------------------------------------ reset
    def reset(
        self,
        seed: int | None = None,
        episodes: Sequence[int] | torch.Tensor | None = None,
        maps: torch.Tensor | None = None,
        poses: torch.Tensor | None = None,
    ) -> None:
        """Start B new episodes.

        seed: the run's seed (None: a fresh random one, kept in `self.seed`).
        episodes: `[B]` episode ids (default 0..B−1); episode k's map, start pose and noise
            depend only on (seed, k) (see rl_mapping.seeding).
        maps: optional `[B, N, N]` bool true maps (True = occupied) instead of the prior.
        poses: optional `[B, 2]` start poses (row, col) on free cells of `maps`; default
            uniform over all cells, the start cell then forced free (released code).
        """
        B, N, T = self.num_envs, self.size, self.episode_length
        K = len(self.sensor_offsets)
        if seed is None:
            seed = secrets.randbelow(SEED_RANGE.stop)
        if seed not in SEED_RANGE:
            raise ValueError(f"seed={seed} is not allowed: an integer in [0, 2**30)")
        episodes = self._check_episodes(episodes)
        if maps is not None:
            maps = self._check_maps(maps)
        if poses is not None:
            poses = self._check_poses(poses, maps)

        drawn_maps, drawn_cells = [], []
        sensor_noise = torch.empty(B, T, K)
        policy_noise = torch.empty(B, T)
        gen = torch.Generator()
        for b, episode in enumerate(episodes.tolist()):  # once per episode, not per step
            if maps is None:
                gen.manual_seed(episode_seed(seed, episode, "map"))
                drawn_maps.append(self.prior(self.cfg, gen))
            if poses is None:
                gen.manual_seed(episode_seed(seed, episode, "pose"))
                if self.start_on_free and maps is None:
                    free = (~drawn_maps[-1].reshape(-1)).nonzero()[:, 0]
                    drawn_cells.append(free[torch.randint(len(free), (), generator=gen)])
                else:
                    drawn_cells.append(torch.randint(N * N, (), generator=gen))
            gen.manual_seed(episode_seed(seed, episode, "sensor"))
            torch.rand(T, K, generator=gen, out=sensor_noise[b])
            gen.manual_seed(episode_seed(seed, episode, "policy"))
            torch.rand(T, generator=gen, out=policy_noise[b])

        maps = (torch.stack(drawn_maps) if maps is None else maps).reshape(B, N * N).clone()
        if poses is None:
            start = torch.stack(drawn_cells)
            maps[torch.arange(B), start] = False  # the start cell is free
            poses = torch.stack([start // N, start % N], -1)

        self.occupied = torch.ones(B, self.side**2, dtype=torch.bool, device=self.device)
        self.occupied[:, self.interior] = maps.to(self.device)
        # Belief 0.5 everywhere (log-odds 0) although the prior is 0.1; no reading at reset.
        self.logodds = torch.full((B, self.side**2), torch.inf, device=self.device)
        self.logodds[:, self.interior] = 0.0
        self.features = belief.cell_features(self.logodds)
        self.was_read = torch.zeros(B, self.side**2, dtype=torch.bool, device=self.device)
        poses = poses.to(self.device, torch.long)
        self.cell = (poses[:, 0] + self.pad) * self.side + poses[:, 1] + self.pad
        self.sensor_noise = sensor_noise.to(self.device)
        self.policy_noise = policy_noise.to(self.device)
        self.seed, self.episodes, self.t = seed, episodes, 0

    # ------------------------------------------------------------------ step
    def step(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Move, read, update the belief. actions `[B]` long → reward `[B]` (nats), done `[B]`.

        `done` marks the end of the T-step episode (a time limit, which the paper's A2C treats
        as terminal); every env ends together, after which `reset` starts the next batch.
        """
        if self.episodes is None or self.t >= self.episode_length:
            raise RuntimeError("the episode is over (or never started): call reset() first")
        self._check_actions(actions)

        # Move unless the target is occupied or outside (the step still counts).
        target = self.cell + self.move_offsets[actions]
        blocked = self.occupied.gather(1, target[:, None])[:, 0]
        self.cell = torch.where(blocked, self.cell, target)

        # Read the cells around the new pose; Bayes filter l += Δ. This sum never meets
        # inf − inf: a certain cell is certain of its true state, which every reading of a
        # perfect sensor confirms.
        cells = self.cell[:, None] + self.sensor_offsets  # [B, K]
        delta = self.sensor.read(self.occupied.gather(1, cells), self.sensor_noise[:, self.t])
        new = self.logodds.gather(1, cells) + delta
        # The robot's own cell (among the read cells) is known free from now on.
        new = torch.where(cells == self.cell[:, None], -torch.inf, new)

        old_entropy = belief.unscale_entropy(self.features[:, 1].gather(1, cells))
        new_features = belief.cell_features(new)  # [B, 2, K]
        self.logodds.scatter_(1, cells, new)
        self.features.scatter_(2, cells[:, None, :].expand_as(new_features), new_features)
        self.was_read.scatter_(1, cells, True)
        reward = (old_entropy - belief.unscale_entropy(new_features[:, 1])).sum(1)

        self.t += 1
        done = torch.full((self.num_envs,), self.t >= self.episode_length, device=self.device)
        return reward, done

    # ------------------------------------------------------------------ observe
    def observe(self, out: torch.Tensor | None = None) -> torch.Tensor:
        """s_t = [C_t, H(C_t)] scaled to [−1, 1]: `[B, 2, 2N−1, 2N−1]` float32, centred on the
        robot (at index (N−1, N−1)), outside the map probability 1 and entropy 0.
        `out` (e.g. a slot of rollout storage) is written in place if given."""
        grid = self._interior(self.features)  # [B, 2, N, N], a strided view
        return belief.centre(grid, self.pose, belief.OUTSIDE_FEATURES, out)

    def _interior(self, grid: torch.Tensor) -> torch.Tensor:
        """`[B, ..., P²]` padded grid → `[B, ..., N, N]` view of the map's cells."""
        P, p, N = self.side, self.pad, self.size
        return grid.unflatten(-1, (P, P))[..., p : p + N, p : p + N]

    # ------------------------------------------------------------------ read access
    @property
    def pose(self) -> torch.Tensor:
        """Robot poses (row, col) `[B, 2]` long."""
        return torch.stack([self.cell // self.side, self.cell % self.side], -1) - self.pad

    @property
    def maps(self) -> torch.Tensor:
        """True maps `[B, N, N]` bool (True = occupied)."""
        return self._interior(self.occupied)

    @property
    def belief_logodds(self) -> torch.Tensor:
        """Log-odds `[B, N, N]` (−inf: known free)."""
        return self._interior(self.logodds)

    @property
    def belief(self) -> torch.Tensor:
        """Occupancy probabilities `[B, N, N]`."""
        return belief.logodds_to_prob(self.belief_logodds)

    @property
    def cell_entropy(self) -> torch.Tensor:
        """Entropy of each cell in nats `[B, N, N]`."""
        return belief.entropy_from_logodds(self.belief_logodds)

    def total_entropy(self) -> torch.Tensor:
        """H(b_t) summed over all cells, in nats `[B]`."""
        return self.cell_entropy.sum((1, 2))

    def coverage(self) -> torch.Tensor:
        """Fraction of map cells read at least once `[B]`."""
        return self._interior(self.was_read).float().mean((1, 2))

    def map_accuracy(self) -> torch.Tensor:
        """Fraction of cells whose most likely state (p > 0.5: occupied) is the true one `[B]`."""
        return ((self.belief_logodds > 0) == self.maps).float().mean((1, 2))

    def action_noise(self) -> torch.Tensor:
        """This step's uniform draw `[B]` in [0, 1) for a stochastic policy, from the episode's
        own stream, so a sampled action does not depend on the batch the episode runs in."""
        return self.policy_noise[:, min(self.t, self.episode_length - 1)]

    # ------------------------------------------------------------------ input checks
    def _check_actions(self, actions: torch.Tensor) -> None:
        if actions.shape != (self.num_envs,):
            raise ValueError(
                f"actions has shape {tuple(actions.shape)}: expected ({self.num_envs},)"
            )
        if actions.dtype not in (torch.int64, torch.int32, torch.int16, torch.int8, torch.uint8):
            raise ValueError(f"actions has dtype {actions.dtype}: expected an integer dtype")
        # The range check reads the values: free on the CPU; on a GPU it would be a host sync,
        # so there the move table's own bounds check (a device-side assert) guards instead.
        if actions.device.type == "cpu" and (
            bool((actions < 0).any()) or bool((actions >= self.num_actions).any())
        ):
            raise ValueError(
                f"actions must lie in [0, {self.num_actions - 1}], got "
                f"min {int(actions.min())}, max {int(actions.max())}"
            )

    def _check_episodes(self, episodes: Sequence[int] | torch.Tensor | None) -> torch.Tensor:
        if episodes is None:
            return torch.arange(self.num_envs)
        episodes = torch.as_tensor(episodes, dtype=torch.long).cpu()
        if episodes.shape != (self.num_envs,):
            raise ValueError(
                f"episodes has shape {tuple(episodes.shape)}: expected ({self.num_envs},)"
            )
        if bool((episodes < 0).any()) or bool((episodes >= 2**32).any()):
            raise ValueError("episodes must lie in [0, 2**32)")
        return episodes

    def _check_maps(self, maps: torch.Tensor) -> torch.Tensor:
        expected = (self.num_envs, self.size, self.size)
        if tuple(maps.shape) != expected:
            raise ValueError(f"maps has shape {tuple(maps.shape)}: expected {expected}")
        if maps.dtype != torch.bool:
            raise ValueError(f"maps has dtype {maps.dtype}: expected torch.bool")
        return maps

    def _check_poses(self, poses: torch.Tensor, maps: torch.Tensor | None) -> torch.Tensor:
        if tuple(poses.shape) != (self.num_envs, 2):
            raise ValueError(f"poses has shape {tuple(poses.shape)}: expected ({self.num_envs}, 2)")
        poses = poses.cpu().long()
        if bool((poses < 0).any()) or bool((poses >= self.size).any()):
            raise ValueError(f"poses must lie in [0, {self.size - 1}] (row, col)")
        if maps is None:
            raise ValueError("poses given without maps: a drawn map may be occupied there")
        on_occupied = maps.cpu()[torch.arange(self.num_envs), poses[:, 0], poses[:, 1]]
        if bool(on_occupied.any()):
            b = int(on_occupied.nonzero()[0, 0])
            raise ValueError(f"poses[{b}]={poses[b].tolist()} is on an occupied cell")
        return poses
