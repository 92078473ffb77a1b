"""One compiled kernel for a small batch's step + observation (speed: the one-env path).

At B = 1 a step and an observation are ~40 tiny tensor ops, and eager torch pays a fixed
~5–10 µs an op on a CPU: the time is the framework's, not the arithmetic. `fused_step` is the
env's step (`MappingEnv._advance`) and its observation (`Observer`, gathered through the window
tables) for the default options, written as one pure function of tensors. AOTInductor
(torch.export, then one C++ library, every size symbolic) builds it ahead of time, once per
machine and torch version, into a cache folder, so that a call skips torch.compile's guards.

It is an implementation of the same maths, not a model change: the library is checked against
the eager env bit for bit (states, observations, rewards) before a process first uses it, and
the rewards are summed outside it, in eager torch's order. Where it cannot be used (another
option, a GPU, a failed build or check) the env runs eagerly, with a warning in the last two
cases. `RL_MAPPING_KERNEL=eager` (or `MappingEnv(..., kernel="eager")`) turns it off;
`RL_MAPPING_CACHE` moves the cache (default `~/.cache/rl_mapping`).
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import os
import platform
import sys
import tempfile
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from rl_mapping.env import belief

if TYPE_CHECKING:
    from rl_mapping.env.state import EnvState

# `env` arguments are MappingEnvs, not imported here (mapping_env imports this module).
MappingEnv = Any

KERNELS = ("auto", "eager", "fused")
# `auto` fuses batches of at most this many rows: one kernel a step wins below it, eager
# torch's vectorised ops above (`python -m research.speed_probes`, one thread, 2-core AMD EPYC,
# three runs: 3.5–5.0× eager at B = 1, 2.5–3.9× at 2, 1.8–3.0× at 4, 1.2–2.0× at 8; a
# static-shape build ran at 0.5× at 16).
FUSED_ROWS = 8
CHECK_STEPS = 40  # steps of a two-env episode checked bit for bit before first use


def fused_step(
    occupied: torch.Tensor,
    logodds: torch.Tensor,
    features: torch.Tensor,
    was_read: torch.Tensor,
    cell: torch.Tensor,
    moves: torch.Tensor,
    sensor_noise: torch.Tensor,
    t: torch.Tensor,
    tables: tuple[torch.Tensor, ...],
    out: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor]:
    """The default env's step at time `t` and the observation after it, on B episodes.

    occupied, logodds, was_read `[B, P²]`, features `[B, 2, P²]` (updated in place), cell `[B]`,
    moves `[B]` (flat offsets), sensor_noise `[B, T, 1, K]`, t `[1]` long, `tables`
    (`fused_tables`), out `[B, 2, W, W]` (written) → (the new cells `[B]`, each read cell's
    entropy drop `[B, K]`). The same ops as `MappingEnv._advance` and `Observer`'s gather.
    """
    offsets, accuracy, logodds_step, known_free, window_start, window_cells, window_offsets = tables
    B = cell.shape[0]
    target = cell + moves
    blocked = occupied.gather(1, target.view(B, 1)).view(-1)
    new_cell = torch.where(blocked, cell, target)
    own = new_cell[:, None]
    cells = own + offsets  # [B, K]
    noise = sensor_noise.index_select(1, t).reshape(B, -1)
    says_occupied = occupied.gather(1, cells) == (noise < accuracy)
    delta = torch.where(says_occupied, logodds_step, -logodds_step)
    old_entropy = belief.unscale_entropy(features[:, 1].gather(1, cells))
    new = torch.where(cells == own, known_free, logodds.gather(1, cells) + delta)
    logodds.scatter_(1, cells, new)
    new_features = belief.cell_features(new)  # [B, 2, K]
    features.scatter_(2, cells[:, None, :].expand_as(new_features), new_features)
    was_read.scatter_(1, cells, True)
    drop = old_entropy - belief.unscale_entropy(new_features[:, 1])
    where = window_cells[window_start[new_cell][:, None] + window_offsets.reshape(-1)]  # [B, W²]
    out.view(B, 2, -1).copy_(torch.gather(features, 2, where[:, None, :].expand(-1, 2, -1)))
    return new_cell, drop


# The EnvConfig fields the kernel follows (through the env's tables), or that only `reset` or
# another sensor reads. Every other field must keep its default: a new option runs eagerly
# until the kernel learns it.
FOLLOWED = {"size", "map", "prior", "sensor_radius", "sensor_accuracy", "sensor_range",
            "sensor_fov", "episode_length", "num_actions"}  # fmt: skip


def unsupported(env: MappingEnv) -> str | None:
    """Why `fused_step` cannot run `env` (None: it can)."""
    cfg, default = env.cfg, type(env.cfg)()
    bad = [
        f"env.{f}"
        for f in vars(cfg)
        if f not in FOLLOWED and getattr(cfg, f) != getattr(default, f)
    ]
    if env.device.type != "cpu":
        bad.append("the device")
    if bad or env.turning or env.repeats or env.fixed_tables[1].shape[-1] > 0:
        keys = ", ".join(bad) or "the sensor"
        return f"the fused kernel runs the default options on the CPU only ({keys} differ)"
    return None


def fused_tables(env: MappingEnv) -> tuple[torch.Tensor, ...]:
    """`fused_step`'s constant tables for `env`."""
    sensor, obs = env.sensor, env.observer
    return (
        env.fixed_tables[0],
        torch.tensor(sensor.accuracy),
        torch.tensor(sensor.logodds_step),
        env.known_free,
        obs.window_start,
        obs.window_cells,
        obs.window_offsets.view(env.cfg.window, env.cfg.window),  # flat in the kernel
    )


class FusedKernel:
    """`fused_step` built for one env's shapes: `kernel(state, moves, t, out)` → drops `[B, K]`,
    the state's cell replaced by the new one."""

    def __init__(self, runner: Any, tables: tuple[torch.Tensor, ...]):
        self.runner, self.tables = runner, tables
        # The loader's own entry takes the flat tensor list: the package's __call__ parses
        # its input and output specs again on every call (~40 µs at B = 1, half the kernel).
        self.boxed_run = getattr(getattr(runner, "loader", None), "boxed_run", None)

    def __call__(self, st: EnvState, moves: torch.Tensor, t: torch.Tensor, out: torch.Tensor):
        state = [st.occupied, st.logodds, st.features, st.was_read, st.cell]
        if self.boxed_run is not None:
            st.cell, drop = self.boxed_run([*state, moves, st.sensor_noise, t, *self.tables, out])
        else:
            st.cell, drop = self.runner(*state, moves, st.sensor_noise, t, self.tables, out)
        return drop


class _Step(torch.nn.Module):
    def forward(self, occupied, logodds, features, was_read, cell, moves, noise, t, tables, out):
        return fused_step(occupied, logodds, features, was_read, cell, moves, noise, t, tables, out)


def cache_folder() -> Path:
    """$RL_MAPPING_CACHE/kernels, else ~/.cache/rl_mapping/kernels (an empty or blank
    $RL_MAPPING_CACHE or $XDG_CACHE_HOME counts as unset: never the current directory)."""
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    default = Path(xdg or Path.home() / ".cache") / "rl_mapping"
    chosen = os.environ.get("RL_MAPPING_CACHE", "").strip()
    return Path(chosen or default) / "kernels"


def library_path() -> Path:
    return cache_folder() / f"fused_step_{cache_key()}.pt2"


def cache_key() -> str:
    """What the built library depends on: the kernel's code, torch and the processor."""
    try:
        cpu = next(
            line
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("flags")
        )
    except (OSError, StopIteration):
        cpu = platform.processor()
    parts = (
        _KERNEL_CODE,
        torch.__version__,
        platform.machine(),
        cpu,
    )
    return hashlib.sha256(repr(parts).encode()).hexdigest()[:20]


def example_arguments(env: MappingEnv) -> tuple:
    """Arguments of the shapes `fused_step` is exported for (two envs, two steps)."""
    model = type(env)(type(env.cfg)(**{**vars(env.cfg), "episode_length": 2}), 2, "cpu", "eager")
    model.reset(seed=0)
    st = model.state
    assert st is not None
    moves = torch.zeros(2, dtype=torch.long)
    out = torch.empty(2, 2, env.cfg.window, env.cfg.window)
    return (st.occupied, st.logodds, st.features, st.was_read, st.cell, moves, st.sensor_noise,
            torch.zeros(1, dtype=torch.long), fused_tables(model), out)  # fmt: skip


def build(env: MappingEnv, path: Path) -> None:
    """Export `fused_step` for batches of 1 … FUSED_ROWS rows and any episode length and
    build it into the package `path` (~20 s; written whole or not at all)."""
    from torch import _inductor

    # Every size is symbolic, so that one library serves every map and sensor size.
    Dim = torch.export.Dim
    rows, steps, cells = Dim("rows", min=1, max=FUSED_ROWS), Dim("steps"), Dim("cells")
    read, window, span = Dim("read"), Dim("window"), Dim("span")
    grid = {0: rows, 1: cells}
    tables = ({0: read}, None, None, None, {0: cells}, {0: span}, {0: window, 1: window})
    shapes = (
        grid, grid, {0: rows, 2: cells}, grid, {0: rows}, {0: rows},
        {0: rows, 1: steps, 3: read}, None, tables, {0: rows, 2: window, 3: window},
    )  # fmt: skip
    args = tuple(a.clone() if isinstance(a, torch.Tensor) else a for a in example_arguments(env))
    path.parent.mkdir(parents=True, exist_ok=True)
    # One thread: a batch of ≤ 8 rows is too small to share (an OpenMP region costs more than
    # it saves), and the library is then the same whichever thread count built it.
    with warnings.catch_warnings(), _inductor.config.patch({"cpp.threads": 1}):
        warnings.simplefilter("ignore")  # torch.export's deprecation notices
        exported = torch.export.export(_Step(), args, dynamic_shapes=shapes)
        with tempfile.TemporaryDirectory(dir=path.parent) as scratch:
            built = _inductor.aoti_compile_and_package(
                exported, package_path=f"{scratch}/{path.name}"
            )
            os.replace(built, path)


def check(kernel: FusedKernel, env: MappingEnv) -> str | None:
    """Run the kernel beside the eager env on two episodes (`CHECK_STEPS` steps) → None if
    states, observations and rewards are equal bit for bit, else what differed."""
    cfg = type(env.cfg)(**{**vars(env.cfg), "episode_length": CHECK_STEPS})
    eager, fused = type(env)(cfg, 2, "cpu", "eager"), type(env)(cfg, 2, "cpu", "eager")
    eager.reset(seed=1)
    fused.reset(seed=1)
    gen = torch.Generator().manual_seed(1)
    out, out_fused = (
        torch.empty(2, 2, cfg.window, cfg.window),
        torch.empty(2, 2, cfg.window, cfg.window),
    )
    st = fused.state
    assert st is not None
    for t in range(CHECK_STEPS):
        actions = torch.randint(cfg.num_actions, (2,), generator=gen)
        reward, _ = eager.step(actions)
        eager.observe(out)
        drop = kernel(st, fused.move_offsets.index_select(0, actions), torch.tensor([t]), out_fused)
        for name, a, b in (
            ("reward", reward, drop.sum(1)),
            ("observation", out, out_fused),
            ("belief", eager.logodds, st.logodds),
            ("belief's features", eager.features, st.features),
            ("cell", eager.cell, st.cell),
            ("coverage", eager.was_read, st.was_read),
        ):
            if not torch.equal(a, b):
                return f"the {name} at step {t}"
    return None


@contextlib.contextmanager
def _locked(path: Path):
    """Hold an exclusive lock on `path` (one process builds; the others wait for it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as handle:
        try:
            import fcntl

            fcntl.flock(handle, fcntl.LOCK_EX)
        except ImportError:  # no POSIX locks: a rare duplicate build, then one os.replace wins
            pass
        yield


def requested(kernel: str | None = None) -> tuple[str, str]:
    """(the kernel asked for, where it was asked: "kernel" or "RL_MAPPING_KERNEL"); an
    unknown name is refused in one line (ConfigError)."""
    from rl_mapping.config import ConfigError

    source = "kernel" if kernel is not None else "RL_MAPPING_KERNEL"
    kernel = kernel if kernel is not None else os.environ.get("RL_MAPPING_KERNEL", "auto")
    if kernel not in KERNELS:
        raise ConfigError(f"{source}={kernel!r} is not allowed: choose one of {KERNELS}")
    return kernel, source


def config_problem(cfg, rows: int, device: str = "cpu") -> str | None:
    """Why the fused kernel cannot run `rows` envs of `cfg` on `device`, judged from the
    config alone (train.py and evaluate.py refuse RL_MAPPING_KERNEL=fused with it before a
    run dir is made); None when it can."""
    default = type(cfg)()
    bad = [
        f"env.{f}"
        for f in vars(cfg)
        if f not in FOLLOWED and getattr(cfg, f) != getattr(default, f)
    ]
    if cfg.sensor != "local":
        bad.append("env.sensor")
    if device != "cpu":
        bad.append("the device")
    if bad:
        return (
            f"the fused kernel runs the default options on the CPU only ({', '.join(bad)} differ)"
        )
    if rows > FUSED_ROWS:
        return f"the fused kernel runs at most {FUSED_ROWS} envs, not {rows}"
    return None


def check_request(cfg, rows: int, device: str = "cpu", what: str = "envs") -> None:
    """Refuse at start (ConfigError) an $RL_MAPPING_KERNEL that cannot run `rows` `what`."""
    from rl_mapping.config import ConfigError

    kernel, source = requested()
    why_not = config_problem(cfg, rows, device) if kernel == "fused" else None
    if why_not is not None:
        raise ConfigError(f"{source}='fused' is not possible for {what}: {why_not}")


def choose(env: MappingEnv, kernel: str | None) -> str:
    """ "eager" or "fused" for `env` given `kernel` (None: $RL_MAPPING_KERNEL, default "auto")."""
    from rl_mapping.config import ConfigError

    kernel, source = requested(kernel)
    why_not = unsupported(env)
    if why_not is None and env.rows > FUSED_ROWS:
        why_not = f"the fused kernel runs at most {FUSED_ROWS} envs, not {env.rows}"
    if kernel == "fused" and why_not is not None:
        raise ConfigError(f"{source}='fused' is not possible here: {why_not}")
    return "fused" if kernel != "eager" and why_not is None else "eager"


_LOADED: dict[str, Any] = {}  # cache file → the loaded library, or None where it failed
_CHECKED: dict[tuple, str | None] = {}  # (cache file, env config) → what differed, or None


def load(env: MappingEnv) -> FusedKernel | None:
    """The kernel for `env`, built on first use and checked once a process for each env
    config against the eager env (None: that failed; warned)."""
    path = library_path()
    if str(path) not in _LOADED:
        try:
            _LOADED[str(path)] = _loaded(env, path)
        except OSError as error:  # a cache folder that cannot be written
            warnings.warn(
                f"the fused kernel's cache {path.parent} cannot be used ({error}); the env "
                "runs eagerly (set RL_MAPPING_CACHE to a writable folder)",
                stacklevel=3,
            )
            _LOADED[str(path)] = None
    runner = _LOADED[str(path)]
    if runner is None:
        return None
    kernel = FusedKernel(runner, fused_tables(env))
    config = (str(path), repr(env.cfg))
    if config not in _CHECKED:
        try:
            _CHECKED[config] = check(kernel, env)
        except Exception as error:  # a loadable but foreign library: its call fails
            _CHECKED[config] = f"it failed to run ({type(error).__name__}: {str(error)[:200]})"
        if _CHECKED[config] is not None:
            warnings.warn(
                f"the fused kernel differs from the eager env ({_CHECKED[config]}) with "
                f"{env.cfg}; this env runs eagerly",
                stacklevel=3,
            )
    return kernel if _CHECKED[config] is None else None


def _loaded(env: MappingEnv, path: Path) -> Any:
    """The library at `path`, built first where it is missing or cannot be loaded."""
    from torch import _inductor

    with _locked(path.with_suffix(".lock")):
        if path.exists():
            try:
                return _inductor.aoti_load_package(str(path))
            except Exception:  # a corrupt or foreign file: build it again
                path.unlink()
        print(
            f"rl-mapping: building the one-env kernel once for this machine (~20 s): {path}",
            file=sys.stderr,
        )
        try:
            build(env, path)
            return _inductor.aoti_load_package(str(path))
        except Exception as error:  # no C++ compiler, an export limit, ...
            warnings.warn(
                f"the fused kernel could not be built ({type(error).__name__}: {error}); the "
                "env runs eagerly (RL_MAPPING_KERNEL=eager silences this)",
                stacklevel=4,
            )
            return None


# The code the library is built from (read once: a comment elsewhere does not rebuild it).
_KERNEL_CODE = "".join(inspect.getsource(f) for f in (fused_step, example_arguments, build))
