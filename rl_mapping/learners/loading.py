"""Loading a trained agent: a checkpoint file, a run dir, or an ensemble of them, checked
against the env it will face (`policy=checkpoint policy.path=...`)."""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path

from rl_mapping import checkpoint
from rl_mapping.checkpoint import CheckpointError
from rl_mapping.compose import override, validate
from rl_mapping.config import ConfigError, EnvConfig, TrainApp
from rl_mapping.env.observation import observation_channels
from rl_mapping.learners.nets import Ensemble, build, with_planner_prior

# Keys that fix the observation and action shapes: an agent only runs where they match.
SHAPE_KEYS = (
    "size",
    "num_actions",
    "time_channel",
    "bump_channel",
    "visited_channel",
    "coord_channels",
)


ENSEMBLE_FILE = "ensemble.json"  # {"members": [checkpoint files or run dirs, relative to it]}


def write_ensemble(folder: Path, members: list[Path]) -> Path:
    """An ensemble dir: `folder/ensemble.json` naming `members` relative to it (so the folder
    and its members move together), what `load_agent(folder)` reads as one agent."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = [os.path.relpath(Path(m).resolve(), folder.resolve()) for m in members]
    file = folder / ENSEMBLE_FILE
    file.write_text(json.dumps({"members": paths}, indent=1) + "\n")
    return file


MAX_MEMBERS = 32  # agents in one ensemble.json


def load_ensemble(file: Path, env_cfg: EnvConfig, device: str, transfer: bool = False):
    """The members named by an ensemble.json, each checked as `load_agent` checks one, as
    one `nets.Ensemble`; they must share an arch. → (ensemble, first member's config, file)."""
    try:
        members = json.loads(file.read_text())["members"]
        assert isinstance(members, list) and members and all(isinstance(m, str) for m in members)
    except (ValueError, KeyError, TypeError, AssertionError):
        raise CheckpointError(
            f'{file} is not an ensemble file: it must hold {{"members": [paths, ...]}} '
            "(checkpoint files or run dirs, relative to it)"
        ) from None
    if len(members) > MAX_MEMBERS:
        raise CheckpointError(
            f"{file} names {len(members)} members: at most {MAX_MEMBERS} (each acts on every "
            "step: an ensemble's time and memory grow with its size)"
        )
    nested = [m for m in members if (file.parent / m / ENSEMBLE_FILE).is_file()]
    if nested:
        raise CheckpointError(
            f"{file}: member {nested[0]!r} is an ensemble itself (itself or another): members "
            "must be checkpoint files or run dirs of single agents"
        )
    nets, apps = [], []
    for member in members:
        net, app, _ = load_agent(str(file.parent / member), env_cfg, device, transfer)
        nets.append(net)
        apps.append(app)
    if any(getattr(app.algo, "prior", None) for app in apps):
        raise CheckpointError(
            f"{file}: a member acts with a planner prior (algo.prior): ensembles of such "
            "agents are not supported (each would need its own planner)"
        )
    arches = {repr(app.arch) for app in apps}
    if len(arches) > 1:
        raise CheckpointError(f"{file}: its members differ in arch: {sorted(arches)}")
    return Ensemble(nets).eval(), apps[0], file


def load_agent(
    path: str,
    env_cfg: EnvConfig,
    device: str,
    transfer: bool = False,
    key: str = "policy.path",
):
    """A trained net from a checkpoint file or run dir, checked against the env it will face;
    a dir with an ensemble.json gives its members as one `nets.Ensemble`.

    The env config must equal the one it was trained on; with `transfer`, only the keys that
    fix the shapes (SHAPE_KEYS) must. Raises CheckpointError naming every differing key and
    the overrides that match them; `key` names the setting the path came from.
    """
    if (Path(path) / ENSEMBLE_FILE).is_file():
        return load_ensemble(Path(path) / ENSEMBLE_FILE, env_cfg, device, transfer)
    try:
        file = checkpoint.resolve(path)
        state = checkpoint.load(file, device)
    except CheckpointError as err:  # name the setting the path came from
        raise CheckpointError(f"{key}: {err}") from None

    try:
        app = validate(state["config"], TrainApp)
    except ConfigError as err:
        raise CheckpointError(f"checkpoint {file} holds a bad config: {err}") from None
    wanted = asdict(env_cfg)
    differ = {
        name: trained
        for name, trained in asdict(app.env).items()
        if wanted[name] != trained and (name in SHAPE_KEYS or not transfer)
    }
    if differ:

        def overrides(values: dict) -> str:
            return " ".join(override(f"env.{name}", v) for name, v in values.items())

        paste = overrides(differ)
        hint = f"add {paste}"
        if key == "policy.path" and not set(differ) & set(SHAPE_KEYS):
            hint += " (or policy.transfer=true to evaluate it in this env anyway)"
        raise CheckpointError(
            f"{key}: checkpoint {file} was trained with {paste}, this env has "
            f"{overrides({name: wanted[name] for name in differ})}: {hint}"
        )
    channels = observation_channels(app.env)
    if channels != observation_channels(env_cfg):
        raise CheckpointError(
            f"checkpoint {file} reads {channels} observation channels but env (sensor "
            f"{env_cfg.sensor!r}, num_agents={env_cfg.num_agents}) gives "
            f"{observation_channels(env_cfg)}: a sensor that turns adds one, num_agents > 1 one"
        )
    net = build(app.arch, app.env.window, app.env.num_actions, channels, app.env.levels)
    net = net.to(device)
    try:
        net.load_state_dict(state["model"])
    except RuntimeError as err:
        raise CheckpointError(f"checkpoint {file}: weights do not fit: {err}") from None
    net.eval()
    return with_planner_prior(net, app), app, file
