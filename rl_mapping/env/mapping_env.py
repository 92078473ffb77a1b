"""MappingEnv: B Disaster Mapping episodes held as tensors on one device, stepped in lock-step.

Each episode has D = `num_agents` drones (default 1: the paper) sharing one map and one belief.
Policies see one row per drone, env-major (row b·D + d is drone d of episode b): observations
`[B·D, C, 2N−1, 2N−1]` (or their multi-scale view), actions `[B·D]`; D = 1: a row an episode.

The map is stored padded by a border of `pad` cells (at least the sensor's reach) that stand
for the outside: occupied, and known occupied in the belief (log-odds +inf). A move into the
border is blocked like a move into a building, and a reading of a border cell changes nothing
(inf ± L = inf), so `step` needs no bounds checks. The state is one record, `EnvState`
(rl_mapping/env/state.py: the true maps, the belief and its features, coverage, failed moves, the
drones' cells and headings, the noise streams, t), read as the env's own attributes
(`env.logodds` is `env.state.logodds`); the observation is built by rl_mapping/env/observation.py.

`step` touches only the cells the sensors read: the reward is the entropy those cells lost, so
no pass over the whole grid is needed. With several drones (or a sensor whose footprint is
padded) a cell can be read more than once in a step; the readings are then summed into its
log-odds (independent readings multiply likelihoods), and the cell's entropy drop is counted
once. Drones fly: two may share a cell, but not enter a building. No Python loop over envs or
cells and no host sync, so it runs unchanged on a GPU. Up to 8 envs of the default options on
the CPU step through one compiled kernel instead (rl_mapping/env/fused.py: the same numbers
bit for bit), which also writes the next observation; `observe` copies it while the state is
the one that step left.
"""

from __future__ import annotations

import secrets
from collections.abc import Sequence

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env import belief, fused, inputs
from rl_mapping.env.observation import Observer, multiscale, observation_shape
from rl_mapping.env.seeding import SEED_RANGE, draw_episodes
from rl_mapping.env.sensors import NUM_HEADINGS, SENSORS
from rl_mapping.env.state import EnvState, Grid, StateField
from rl_mapping.hardware import checked_device
from rl_mapping.names import parse_levels

# Action order of the released code: 0 = down, 1 = up, 2 = right, 3 = left (row, col deltas);
# actions 4 and 5 (the released code's ±30° turns) stay put, turn and read again.
MOVES = ((1, 0), (-1, 0), (0, 1), (0, -1), (0, 0), (0, 0))
TURNS = (0, 0, 0, 0, 1, -1)  # heading change in steps of 30°, counter-clockwise


class MappingEnv:
    # EnvState's fields, read and written as the env's own (env.logodds is env.state.logodds);
    # the check below the class keeps this list equal to EnvState's.
    occupied = StateField[torch.Tensor]()
    logodds = StateField[torch.Tensor]()
    features = StateField[torch.Tensor]()
    was_read = StateField[torch.Tensor]()
    bumped = StateField[torch.Tensor]()
    sensor_noise = StateField[torch.Tensor]()
    policy_noise = StateField[torch.Tensor]()
    cell = StateField[torch.Tensor]()
    heading = StateField[torch.Tensor]()
    episodes = StateField[torch.Tensor]()
    seeds = StateField[torch.Tensor]()
    t = StateField[int]()

    def __init__(
        self,
        cfg: EnvConfig,
        num_envs: int,
        device: str | torch.device = "cpu",
        kernel: str | None = None,
    ):
        """kernel: "auto" (the default, or $RL_MAPPING_KERNEL): small batches of the default
        options step through one compiled kernel (rl_mapping/env/fused.py: the same numbers
        bit for bit), the rest eagerly; "eager": always eagerly; "fused": the kernel or an
        error saying why not."""
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r} is not allowed: an integer >= 1")
        if not isinstance(cfg, EnvConfig):
            raise TypeError(f"cfg is a {type(cfg).__name__}: pass an EnvConfig(...)")
        # built anew, so checked again: a config changed after it was built skipped its checks
        cfg = EnvConfig(**{f: getattr(cfg, f) for f in cfg.__dataclass_fields__})
        self.cfg = cfg
        self.num_envs = num_envs
        self.num_agents = D = cfg.num_agents
        self.rows = num_envs * D  # one row per drone
        self.device = checked_device(device)
        self.size = N = cfg.size
        self.num_actions = cfg.num_actions
        self.episode_length = cfg.episode_length
        self.sensor = SENSORS[cfg.sensor](cfg)
        self.pad = max(1, self.sensor.reach)
        self.side = P = N + 2 * self.pad

        def flat(offsets: torch.Tensor) -> torch.Tensor:  # (row, col) offsets → flat offsets
            return (offsets[:, 0] * P + offsets[:, 1]).to(self.device)

        self.moves = torch.tensor(MOVES[: cfg.num_actions], device=self.device)  # [A, 2]
        self.move_offsets = flat(self.moves)
        self.turns = torch.tensor(TURNS[: cfg.num_actions], device=self.device)
        sensor = self.sensor
        self.turning = sensor.offsets.shape[0] > 1
        self.sensor_offsets = flat(sensor.offsets.flatten(0, 1)).view(sensor.offsets.shape[:2])
        self.sensor_valid = sensor.valid.to(self.device)  # [H, K]
        self.sensor_blockers = flat(sensor.blockers.flatten(0, 2)).view(sensor.blockers.shape[:3])
        # a sensor that ignores the heading reads through its one row of tables every step
        self.fixed_tables = tuple(
            x[0] for x in (self.sensor_offsets, self.sensor_blockers, self.sensor_valid)
        )
        self.known_free = torch.tensor(-torch.inf, device=self.device)
        self.padded_footprint = not bool(sensor.valid.all())
        # A cell may be read twice in a step: then readings are summed and entropy counted once.
        self.repeats = D > 1 or self.padded_footprint
        self.grid = Grid(N, self.pad)
        self.observer = Observer(cfg, sensor, self.grid, self.device)
        self.channels = self.observer.channels
        self.observation_shape = observation_shape(cfg)  # per drone: [C, W, W] or [F]
        self.levels = parse_levels(cfg.levels)
        W = cfg.window  # multiscale: the windows it pools, allocated once
        multi = cfg.observation == "multiscale"
        self._window = (
            torch.empty(self.rows, self.channels, W, W, device=self.device) if multi else None
        )
        rows = torch.arange(N, device=self.device) + self.pad
        self.interior = (rows[:, None] * P + rows[None, :]).reshape(-1)  # [N²] padded indices
        self.seed: int | Sequence[int] | None = None
        self.state: EnvState | None = None  # set by reset
        self.kernel = fused.choose(self, kernel)
        self._kernel_demanded = fused.requested(kernel)[0] == "fused"  # the kernel or an error
        self._fused: fused.FusedKernel | None = None  # built or loaded on the first step
        self._observed: tuple[EnvState, int] | None = None  # the state `_next_obs` shows

    # ------------------------------------------------------------------ reset
    def reset(
        self,
        seed: int | Sequence[int] | None = None,
        episodes: Sequence[int] | torch.Tensor | None = None,
        maps: torch.Tensor | None = None,
        poses: torch.Tensor | None = None,
    ) -> None:
        """Start B new episodes.

        seed: the run's seed (None: a fresh random one, kept in `self.seed`), or one seed per
            env `[B]` (several learners in one batch, each with its own run seed).
        episodes: `[B]` episode ids (default 0..B−1); episode k's map, start poses and noise
            depend only on (seed, k) (see rl_mapping.env.seeding).
        maps: optional `[B, N, N]` bool true maps (True = occupied) instead of the prior.
        poses: optional `[B·D, 2]` start poses (row, col) on free cells of `maps`; default
            uniform over all cells, each start cell then forced free (released code).
        """
        B, D, N = self.num_envs, self.num_agents, self.size
        K = self.sensor_offsets.shape[1]
        if seed is None:
            seed = secrets.randbelow(SEED_RANGE.stop)
        if isinstance(seed, float | str) or not isinstance(seed, int | Sequence | torch.Tensor):
            raise ValueError(
                f"seed={seed!r} is not allowed: an integer in [0, 2**30) or one per env"
            )
        seeds = [seed] * B if isinstance(seed, int) else [s for s in seed]
        seeds = [
            int(s) if isinstance(s, torch.Tensor) and not s.is_floating_point() else s
            for s in seeds
        ]
        if len(seeds) != B:
            raise ValueError(f"seed has {len(seeds)} entries: expected one, or {B} (one per env)")
        for s in seeds:
            if isinstance(s, bool) or not isinstance(s, int) or s not in SEED_RANGE:
                raise ValueError(f"seed={s!r} is not allowed: an integer in [0, 2**30)")
        episodes = inputs.checked_episodes(episodes, B)
        if maps is not None:
            maps = inputs.checked_maps(maps, B, N)
        if poses is not None:
            poses = inputs.checked_poses(poses, maps, B, D, N)

        draws = draw_episodes(
            self.cfg, seeds, episodes.tolist(), K, self.turning, maps is None, poses is None
        )
        maps = draws.maps if maps is None else maps
        assert maps is not None
        maps = maps.reshape(B, N * N).clone()
        if poses is None:
            start = draws.start_cells  # [B, D]
            assert start is not None
            maps.scatter_(1, start, False)  # every start cell is free
            poses = torch.stack([start // N, start % N], -1).view(B * D, 2)

        dev, cells = self.device, self.side**2
        occupied = torch.ones(B, cells, dtype=torch.bool, device=dev)
        occupied[:, self.interior] = maps.to(dev)
        # Belief 0.5 everywhere (log-odds 0) although the prior is 0.1; no reading at reset.
        logodds = torch.full((B, cells), torch.inf, device=dev)
        logodds[:, self.interior] = 0.0
        if self.repeats:  # scratch read counts, kept at 0 between steps
            self._read_count = torch.zeros(B, cells, device=dev)
        poses = poses.to(dev, torch.long)
        self.seed = seed
        self.state = EnvState(
            occupied=occupied,
            logodds=logodds,
            features=belief.cell_features(logodds),
            was_read=torch.zeros(B, cells, dtype=torch.bool, device=dev),
            bumped=torch.zeros(B, cells, dtype=torch.bool, device=dev),
            sensor_noise=draws.sensor_noise.to(dev),
            policy_noise=draws.policy_noise.to(dev),
            cell=(poses[:, 0] + self.pad) * self.side + poses[:, 1] + self.pad,
            heading=draws.headings.to(dev),
            episodes=episodes,
            seeds=torch.tensor(seeds),
            t=0,
        )

    # ------------------------------------------------------------------ state
    def state_dict(self, envs: slice = slice(None)) -> dict:
        """The state of episodes `envs` mid-way (tensors on the CPU): saved with a checkpoint
        taken between episode boundaries, so that a resumed run continues exactly."""
        if self.state is None:
            raise RuntimeError("state_dict() before reset(): call reset() first")
        return self.state.part(envs, self.num_agents)

    def load_state_dicts(self, parts: list[dict]) -> None:
        """Continue the episodes of `parts` (`state_dict` of consecutive env ranges, which
        together cover the batch) exactly where they were saved."""
        state = EnvState.joined(parts, self.device)
        if len(state.episodes) != self.num_envs:
            raise ValueError(
                f"saved env state has {len(state.episodes)} envs: expected {self.num_envs}"
            )
        self.state, self.seed = state, state.seeds.tolist()
        if self.repeats:
            self._read_count = torch.zeros(self.num_envs, self.side**2, device=self.device)

    # ------------------------------------------------------------------ step
    def step(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Move, read, update the belief. actions `[B·D]` long → reward `[B·D]` (nats, the
        episode's shared entropy drop on each of its drones' rows), done `[B·D]`.

        `done` marks the end of the T-step episode (a time limit, which the paper's A2C treats
        as terminal); every env ends together, after which `reset` starts the next batch.
        """
        if self.state is None or self.t >= self.episode_length:
            raise RuntimeError("the episode is over (or never started): call reset() first")
        actions, moves = self._move_offsets(actions)
        st = self.state
        if self.kernel == "fused" and self._fused is None:
            self._start_fused()
        if self._fused is not None:  # the step and the next observation in one call
            drop = self._fused(st, moves, self._time_index[st.t], self._next_obs)
            reward = drop.sum(1)  # eager torch's order of the sum, as in _advance
            self._observed = (st, st.t + 1)
        else:
            noise = st.sensor_noise[:, st.t].reshape(self.num_envs, -1)
            reward = self._advance(st, actions, moves, noise)
        st.t += 1
        done = torch.full((self.rows,), st.t >= self.episode_length, device=self.device)
        return reward, done

    def _start_fused(self) -> None:
        """Load (or build, once per machine) the fused kernel; eager if that failed."""
        self._fused = fused.load(self)
        if self._fused is None:
            if self._kernel_demanded:
                from rl_mapping.config import ConfigError

                raise ConfigError(
                    f"kernel='fused' (or RL_MAPPING_KERNEL=fused): the kernel in "
                    f"{fused.cache_folder()} could not be built, loaded or checked (the warning "
                    "above says why); use kernel='auto' to run eagerly instead"
                )
            self.kernel = "eager"
            return
        W = self.cfg.window
        self._next_obs = torch.empty(self.rows, self.channels, W, W)
        self._time_index = list(torch.arange(self.episode_length)[:, None])  # t as [1] tensors

    def _advance(
        self, st: EnvState, actions: torch.Tensor, moves: torch.Tensor, noise: torch.Tensor
    ) -> torch.Tensor:
        """The step's tensor maths on `st` in place: actions `[B·D]`, their flat cell offsets
        `[B·D]`, this step's sensor noise `[B, D·K]` → reward `[B·D]`."""
        B, D = self.num_envs, self.num_agents

        # Move unless the target is occupied or outside (the step still counts); turn.
        target = st.cell + moves
        blocked = st.occupied.gather(1, target.view(B, D)).view(-1)
        st.cell = torch.where(blocked, st.cell, target)
        if self.cfg.bump_channel:  # a move that stays put (actions 4, 5) tries no cell
            failed = blocked & (moves != 0)
            tried = target.view(B, D)
            st.bumped.scatter_(1, tried, st.bumped.gather(1, tried) | failed.view(B, D))
        if self.turning:
            st.heading = (st.heading + self.turns.index_select(0, actions)) % NUM_HEADINGS

        # Cells each drone reads from its new pose `[B·D, K]`; those it cannot see (a building
        # on the line of sight) and padding are redirected to its own cell, read anyway.
        # The sensor's tables at each drone's heading; a heading-free sensor's one row broadcasts.
        if self.turning:
            tables = (self.sensor_offsets, self.sensor_blockers, self.sensor_valid)
            offsets, blockers, valid = (x[st.heading] for x in tables)
        else:
            offsets, blockers, valid = self.fixed_tables
        own = st.cell[:, None]
        cells = own + offsets
        if blockers.shape[-1] > 0:
            between = (own[:, :, None] + blockers).expand(*cells.shape, -1).reshape(B, -1)
            hidden = st.occupied.gather(1, between).view(*cells.shape, -1).any(-1)
            cells = torch.where(hidden, own, cells)
        if self.padded_footprint:
            cells = torch.where(valid, cells, own)
        cells = cells.view(B, -1)  # [B, D·K]
        delta = self.sensor.read(st.occupied.gather(1, cells), noise)

        # Bayes filter l += Σ Δ over the readings of each cell. This sum never meets inf − inf:
        # a certain cell is certain of its true state, which every reading of a perfect sensor
        # confirms. Each drone's own cell is known free from now on.
        old_entropy = belief.unscale_entropy(st.features[:, 1].gather(1, cells))
        if self.repeats:
            st.logodds.scatter_add_(1, cells, delta)
            st.logodds.scatter_(1, st.cell.view(B, D), -torch.inf)
            new = st.logodds.gather(1, cells)
        else:  # each cell read once: the same sum, without the scatter-add
            new = st.logodds.gather(1, cells) + delta
            new = torch.where(cells == own.view(B, -1), self.known_free, new)
            st.logodds.scatter_(1, cells, new)
        new_features = belief.cell_features(new)  # [B, 2, D·K]
        st.features.scatter_(2, cells[:, None, :].expand_as(new_features), new_features)
        st.was_read.scatter_(1, cells, True)
        drop = old_entropy - belief.unscale_entropy(new_features[:, 1])
        if self.repeats:  # count each cell's drop once: divide by how often it was read
            self._read_count.scatter_add_(1, cells, torch.ones_like(drop))
            drop = drop / self._read_count.gather(1, cells)
            self._read_count.scatter_(1, cells, 0.0)
        reward = drop.sum(1)
        return reward.repeat_interleave(D) if D > 1 else reward

    # ------------------------------------------------------------------ observe
    def observe(self, out: torch.Tensor | None = None) -> torch.Tensor:
        """Each drone's s_t: `[B·D, C, 2N−1, 2N−1]` float32, centred on the drone (at index
        (N−1, N−1)); the channels are listed in rl_mapping/env/observation.py. With
        env.observation=multiscale, `[B·D, F]`: those windows' `observation.multiscale` levels.
        `out` (e.g. a slot of rollout storage) is written in place if given."""
        if self.state is None:
            raise RuntimeError("observe() before reset(): call reset() first")
        shape = (self.rows, *self.observation_shape)
        if out is None:
            out = torch.empty(shape, device=self.device)
        elif out.shape != shape or out.dtype != torch.float32:
            raise ValueError(
                f"out has shape {tuple(out.shape)} and dtype {out.dtype}: expected {shape} float32"
            )
        elif out.device != self.device:
            raise ValueError(f"out is on {out.device}: expected {self.device}")
        window = self._window if self._window is not None else out
        seen = self._observed
        if seen is not None and seen[0] is self.state and seen[1] == self.state.t:
            window.copy_(self._next_obs)  # the fused step wrote it
        else:
            self.observer(self.state, window)
        return out if window is out else multiscale(window, self.levels, out)

    # ------------------------------------------------------------------ read access
    @property
    def pose(self) -> torch.Tensor:
        """Drone poses (row, col) `[B·D, 2]` long."""
        return self.grid.pose(self.cell)

    def cell_index(self) -> torch.Tensor:
        """Each drone's cell as a flat index of the N×N map, row·N + col `[B·D]` long."""
        pose = self.pose
        return pose[:, 0] * self.size + pose[:, 1]

    @property
    def maps(self) -> torch.Tensor:
        """True maps `[B, N, N]` bool (True = occupied)."""
        return self.grid.interior(self.occupied)

    @property
    def belief_logodds(self) -> torch.Tensor:
        """Log-odds `[B, N, N]` (−inf: known free)."""
        return self.grid.interior(self.logodds)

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
        return self.grid.interior(self.was_read).float().mean((1, 2))

    def map_accuracy(self) -> torch.Tensor:
        """Fraction of cells whose most likely state (p > 0.5: occupied) is the true one `[B]`."""
        return ((self.belief_logodds > 0) == self.maps).float().mean((1, 2))

    def action_noise(self) -> torch.Tensor:
        """This step's uniform draw `[B·D]` in [0, 1) for a stochastic policy, from the episode's
        own stream, so a sampled action does not depend on the batch the episode runs in."""
        return self.policy_noise[:, min(self.t, self.episode_length - 1)].reshape(-1)

    def episode_of_row(self, per_row: torch.Tensor) -> torch.Tensor:
        """Per-row values `[B·D, ...]` → `[B, D, ...]`: each episode's drones."""
        return per_row.view(self.num_envs, self.num_agents, *per_row.shape[1:])

    def rows_of(self, per_episode: torch.Tensor) -> torch.Tensor:
        """Per-episode values `[B, ...]` → `[B·D, ...]`, repeated for each drone (a view when
        D = 1, a copy otherwise)."""
        if self.num_agents == 1:
            return per_episode
        return per_episode.repeat_interleave(self.num_agents, 0)

    # ------------------------------------------------------------------ input checks
    def _move_offsets(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Check `actions` `[B·D]` → (them as an index `[B·D]`, int32 or int64; their flat cell
        offsets `[B·D]` long). The range
        check is the lookup's own (index_select refuses an index outside the table, negative
        ones too): on the CPU a clear error at no extra op; on a GPU a device-side assert, as
        reading the values there would be a host sync."""
        if not isinstance(actions, torch.Tensor):
            raise ValueError(
                f"actions is a {type(actions).__name__}: expected a torch.Tensor of "
                f"{self.rows} integers (torch.as_tensor(actions))"
            )
        if actions.shape != (self.rows,):
            raise ValueError(
                f"actions has shape {tuple(actions.shape)}: expected ({self.rows},), one per drone"
            )
        here, there = self.device, actions.device  # metadata, no sync: before a kernel runs
        if there.type != here.type or (here.index is not None and there.index != here.index):
            raise ValueError(
                f"actions is on {actions.device}: expected the env's device, {self.device}"
            )
        if actions.dtype not in (torch.int64, torch.int32, torch.int16, torch.int8, torch.uint8):
            raise ValueError(f"actions has dtype {actions.dtype}: expected an integer dtype")
        index = actions if actions.dtype in (torch.int64, torch.int32) else actions.long()
        try:
            return index, self.move_offsets.index_select(0, index)
        except IndexError:
            raise ValueError(
                f"actions must lie in [0, {self.num_actions - 1}], got "
                f"min {int(actions.min())}, max {int(actions.max())}"
            ) from None


EnvState.check_fields(MappingEnv)
