"""What a policy sees: each drone's centred window of the belief, plus optional channels.

Channels, in order: [C_t, H(C_t)] scaled to [−1, 1] (outside the map probability 1 and
entropy 0: the paper); for a sensor that turns, its footprint from the current heading (+1,
else −1); with env.time_channel, the time left 1 − 2t/T (+1 at the start, −1 at the end);
with env.bump_channel, the cells a move failed to enter (+1, else −1; outside −1); with
env.visited_channel, the cells a drone has stood on after a step, i.e. the belief's
known-free ones (+1, else −1; outside −1); with env.coord_channels, each cell's map row and
column, 2i/(N−1) − 1 (outside, the nearest edge's); with D > 1, the other drones' cells (+1,
else −1). A new channel is a flag of EnvConfig, a count in `observation_channels` and a few
lines in `Observer.__call__`.
"""

from __future__ import annotations

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env import belief
from rl_mapping.env.sensors import SENSORS, Sensor
from rl_mapping.env.state import EnvState, Grid
from rl_mapping.names import parse_levels

# Batches of at most this many drones centre their channels by gathering (see Observer).
GATHER_ROWS = 2  # the crossover measured on a 2-core Xeon: gathers win at 1–2 rows, scatters from 4


def observation_channels(cfg: EnvConfig) -> int:
    """C: scaled probability and entropy, + the sensor's footprint from the current heading
    (sensors that turn), + the time left (env.time_channel), + the failed moves
    (env.bump_channel), + the visited cells (env.visited_channel), + the row and column
    coordinates (env.coord_channels), + the other drones' cells (num_agents > 1)."""
    turning = SENSORS[cfg.sensor](cfg).offsets.shape[0] > 1
    extra = int(turning) + int(cfg.time_channel) + int(cfg.bump_channel)
    extra += int(cfg.visited_channel) + 2 * int(cfg.coord_channels)
    return 2 + extra + int(cfg.num_agents > 1)


def observation_shape(cfg: EnvConfig) -> tuple[int, ...]:
    """What `MappingEnv.observe` writes per drone: `(C, W, W)` for env.observation=window,
    `(C·Σ side²,)` for env.observation=multiscale."""
    C, W = observation_channels(cfg), cfg.window
    if cfg.observation == "window":
        return (C, W, W)
    return (C * sum(side * side for side, _ in parse_levels(cfg.levels)),)


def multiscale(
    window: torch.Tensor, levels: tuple[tuple[int, int], ...], out: torch.Tensor | None = None
) -> torch.Tensor:
    """The multi-scale view of centred windows: window `[R, C, W, W]` → `[R, C·Σ side²]`, each
    level's centred side·scale square mean-pooled in scale×scale blocks, flattened channel by
    channel, levels in order (("15x1,7x7"): the 15×15 crop, then the whole 49×49 window as 7×7
    means, which is what the egocentric net reads). Written into `out` if given."""
    R, W = window.shape[0], window.shape[-1]
    parts = []
    for side, scale in levels:
        span = side * scale
        start = (W - span) // 2
        square = window[:, :, start : start + span, start : start + span]
        if scale > 1:  # the blocks tile the square exactly (twice as fast as a reshape-mean)
            square = torch.nn.functional.avg_pool2d(square, scale)
        parts.append(square.reshape(R, -1))
    if out is None:
        return torch.cat(parts, 1)
    return torch.cat(parts, 1, out=out)


def coordinates(pose: torch.Tensor, size: int) -> torch.Tensor:
    """The map row and column of every cell of the centred window, scaled 2i/(N−1) − 1 (−1 .. 1;
    outside the map, those of the nearest edge, so every channel stays in [−1, 1]): pose
    `[B, 2]` long → `[B, 2, 2N−1, 2N−1]` float32."""
    N = size
    offsets = torch.arange(-(N - 1), N, device=pose.device)  # [W]: window index − centre
    rows = (pose[:, 0, None] + offsets).clamp_(0, N - 1).float().mul_(2 / (N - 1)).sub_(1)
    cols = (pose[:, 1, None] + offsets).clamp_(0, N - 1).float().mul_(2 / (N - 1)).sub_(1)
    W = offsets.numel()
    return torch.stack([rows[:, :, None].expand(-1, -1, W), cols[:, None, :].expand(-1, W, -1)], 1)


def footprint_table(sensor: Sensor, size: int) -> torch.Tensor:
    """The footprint channel from each heading: +1 on the cells the sensor reads, else −1,
    `[H, W²]` float32. Cells beyond the window (a reach over N − 1) lie off the map anyway."""
    N, W = size, 2 * size - 1
    centre = (N - 1) * W + (N - 1)
    shown = sensor.valid & (sensor.offsets.abs() <= N - 1).all(-1)  # [H, K]
    window_offsets = sensor.offsets[..., 0] * W + sensor.offsets[..., 1]  # [H, K]
    index = torch.where(shown, centre + window_offsets, centre)
    table = torch.full((len(window_offsets), W * W), -1.0)
    table.scatter_(1, index, torch.where(shown, 1.0, -1.0))
    table[:, centre] = 1.0  # the own cell (padding wrote there too)
    return table


class Observer:
    """Writes the observation `[B·D, C, 2N−1, 2N−1]` of an EnvState (built once per env)."""

    def __init__(self, cfg: EnvConfig, sensor: Sensor, grid: Grid, device: torch.device):
        D = cfg.num_agents
        self.cfg, self.grid, self.num_agents = cfg, grid, D
        self.channels = observation_channels(cfg)
        self.turning = sensor.offsets.shape[0] > 1
        self.footprints = footprint_table(sensor, cfg.size).to(device)
        # Other drones of the same episode: others[d] lists the D − 1 drones that are not d.
        self.others = torch.tensor(
            [[e for e in range(D) if e != d] for d in range(D)], dtype=torch.long, device=device
        ).view(D, D - 1)
        # Two ways to centre a channel, written bit for bit alike. A small batch, where each
        # op's fixed cost is the time, gathers the window's W² cells through tables
        # (Grid.window_tables: off-map cells read border cell 0, which shows the outside in
        # every grid the env keeps): one op a channel. A large one fills the window and
        # scatters the map's N² cells into it (belief.scatter_window): fewer bytes.
        start, cells = grid.window_tables()
        N, W, span = cfg.size, cfg.window, 3 * cfg.size - 2
        steps = torch.arange(W)
        self.window_start, self.window_cells = start.to(device), cells.to(device)
        self.window_offsets = (steps[:, None] * span + steps[None, :]).reshape(-1).to(device)
        self.centre_shift = belief.centred_index(N, grid.every_pose())[:, 0].to(device)  # [P²]
        self.centre_base = belief.centred_index(N, torch.full((1, 2), N - 1))[0].to(device)

    def __call__(self, state: EnvState, out: torch.Tensor) -> torch.Tensor:
        """Fill `out` `[B·D, C, W, W]` (W = 2N − 1), each drone's window centred on it."""
        cfg, grid, D = self.cfg, self.grid, self.num_agents
        rows, W = out.shape[0], out.shape[-1]
        small = rows <= GATHER_ROWS
        # [B·D, W²] padded cells of each window, or [B·D, N²] window cells of the map's cells
        where = self.window(state.cell) if small else self.centred_index(state.cell)
        self._centre(state.features, belief.OUTSIDE_FEATURES, out[:, :2], where)
        if self.turning:
            out[:, 2].view(rows, -1).copy_(self.footprints[state.heading])
        extra = 2 + int(self.turning)  # the next channel to write
        if cfg.time_channel:  # t is the same for every row (lock-step): no host sync
            out[:, extra].fill_(1.0 - 2.0 * state.t / cfg.episode_length)
            extra += 1
        if cfg.bump_channel:
            self._centre_flags(state.bumped, out[:, extra], where)
            extra += 1
        if cfg.visited_channel:
            self._centre_flags(state.logodds == -torch.inf, out[:, extra], where)
            extra += 1
        if cfg.coord_channels or D > 1:
            pose = grid.pose(state.cell)
        if cfg.coord_channels:
            out[:, extra : extra + 2] = coordinates(pose, cfg.size)
        if D > 1:
            mates = pose.view(-1, D, 2)[:, self.others].view(rows, D - 1, 2)  # [B·D, D−1, 2]
            rel = mates - pose[:, None, :] + (cfg.size - 1)
            channel = out[:, -1].view(rows, -1)
            channel.fill_(-1.0).scatter_(1, rel[..., 0] * W + rel[..., 1], 1.0)
        return out

    def window(self, cell: torch.Tensor) -> torch.Tensor:
        """Each drone's centred window as padded cells: cell `[R]` long → `[R, W²]` long
        (off the map: 0, a border cell)."""
        start = self.window_start[cell]
        return self.window_cells[start[:, None] + self.window_offsets]

    def centred_index(self, cell: torch.Tensor) -> torch.Tensor:
        """`belief.centred_index` of each drone from its padded cell: `[R]` → `[R, N²]`."""
        return self.centre_shift[cell][:, None] + self.centre_base

    def _centre(
        self, grid: torch.Tensor, fill: tuple[float, ...], out: torch.Tensor, where: torch.Tensor
    ) -> None:
        """Padded per-episode channels `[B, c, P²]` → centred into `out` `[B·D, c, W, W]`;
        `where` from `window` (`[B·D, W²]`, a gather) or `centred_index` (`[B·D, N²]`)."""
        rows, channels, W = out.shape[0], out.shape[1], out.shape[-1]
        if where.shape[-1] == W * W:
            index = where[:, None, :].expand(rows, channels, W * W)
            torch.gather(self._per_row(grid), 2, index, out=out.view(rows, channels, W * W))
        else:
            belief.scatter_window(self._per_row(self.grid.interior(grid)), where, fill, out)

    def _centre_flags(self, flags: torch.Tensor, out: torch.Tensor, where: torch.Tensor) -> None:
        """A padded bool grid `[B, P²]` → ±1, centred into `out` `[B·D, W, W]`, −1 outside."""
        rows, W = out.shape[0], out.shape[-1]
        if where.shape[-1] == W * W:
            out.view(rows, W * W).copy_(self._per_row(flags).gather(1, where)).mul_(2).sub_(1)
        else:
            signed = self.grid.interior(flags).float().mul_(2).sub_(1)[:, None]
            belief.scatter_window(self._per_row(signed), where, (-1.0,), out[:, None])

    def _per_row(self, grid: torch.Tensor) -> torch.Tensor:
        """A per-episode grid `[B, ...]` → one per drone `[B·D, ...]` (itself when D = 1)."""
        return grid if self.num_agents == 1 else grid.repeat_interleave(self.num_agents, 0)
