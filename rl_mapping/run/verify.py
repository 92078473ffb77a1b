"""`make verify`: Table 1 checked in minutes, nothing in the repository rewritten.

Evaluates every shipped agent of Table 1 (models/<arch>/seed<s>/) and every planner on the
first `--maps` of the table's held-out maps and compares each map's return with the committed
one (an agent's own eval.json; the planners' results/returns.json, written with the table by
`make reproduce-table`), then prints the committed table. `--maps 1000` checks every map of
the table. The first screen says what will run and, after the first approach, how long the
whole check will take on this machine (the table's recorded evaluation times scaled by how
fast this machine ran that first approach). Exit 1 when a map's return differs.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.runinfo import REPO, busy_note, duration, read_json

ROOT = REPO
RESULTS = ROOT / "results"
MODELS = ROOT / "models"
RETURNS_FILE = "returns.json"  # the planners' per-map returns beside results/table.json
TOLERANCE = 1e-3  # nats a map: other CPUs may round a net's last bits otherwise


@dataclass
class Check:
    """One approach to check: how to make its policy and env, the committed per-map returns,
    and the seconds its 1000-map evaluation took when the table was made."""

    label: str
    policy: Callable[[], Callable]
    env: EnvConfig
    committed: list[float]
    seconds: float


def agent_check(folder: Path) -> Check:
    record = read_json(folder / "eval.json")
    env = EnvConfig(**record["config"]["env"])

    def policy():
        return agent_policy(load_agent(str(folder), env, "cpu")[0])

    label = f"{folder.parent.name} {folder.name} (shipped)"
    return Check(label, policy, env, record["returns"], record.get("seconds", 0.0))


def planner_check(name: str, record: dict) -> Check:
    """A planner row of returns.json, run with the policy options it was recorded with (its
    tuned settings; a record without them ran the policy's defaults)."""
    cfg = PolicyConfig(**record.get("policy_config", {"name": name}))
    return Check(
        name, lambda: make_policy(cfg.name, cfg), EnvConfig(), record["returns"], record["seconds"]
    )


def checks(results: Path | None = None, models: Path | None = None) -> list[Check]:
    """Table 1's approaches: the planners (fastest first) then the shipped agents."""
    results, models = results or RESULTS, models or MODELS
    file = results / RETURNS_FILE
    if not file.is_file():
        raise ConfigError(f"{file} is missing: `make reproduce-table PUBLISH=1` writes it")
    planners = read_json(file).get("returns")
    if not isinstance(planners, dict):
        raise ConfigError(f'{file}: no "returns" record of the planners (not a returns.json)')
    found = [planner_check(name, planners[name]) for name in planners]
    found.sort(key=lambda c: c.seconds)
    table = read_json(results / "table.json")
    for row in table["rows"]:
        if row.get("not_run") or row["approach"] in planners:
            continue
        folders = sorted((models / row["approach"]).glob("seed*"))
        if not folders:
            raise ConfigError(
                f"{models / row['approach']}/seed*/eval.json: no such file (Table 1's "
                f"{row['approach']} row has no shipped agents to check)"
            )
        for folder in folders:
            found.append(agent_check(folder))
    return found


def compare(returns: list[float], committed: list[float]) -> float:
    """The largest |difference| of a map's return from the committed one; inf where either
    is missing or not a finite number (NaN never passes as a match)."""
    n = len(returns)
    try:
        ours = np.asarray(returns, dtype=np.float64)
        theirs = np.asarray(committed[:n], dtype=np.float64)
    except (TypeError, ValueError):
        return float("inf")
    if len(theirs) < n or not (np.isfinite(ours).all() and np.isfinite(theirs).all()):
        return float("inf")
    return float(np.abs(ours - theirs).max())


CHUNK = 50  # maps evaluated at a time: the bar and the estimate move during each approach
CALIBRATION_MAPS = 20  # the first maps of the fastest approach, timed before anything is said


class Pace:
    """This machine's pace against the table's: seconds measured over seconds recorded, over
    everything run so far; the estimate of what is left is the recorded rest times it."""

    def __init__(self, recorded_total: float):
        self.recorded_total, self.recorded_done, self.spent = recorded_total, 0.0, 0.0

    def add(self, recorded: float, took: float) -> None:
        self.recorded_done += recorded
        self.spent += took

    @property
    def factor(self) -> float:
        return self.spent / self.recorded_done if self.recorded_done > 0 else 1.0

    def left(self) -> float:
        """Seconds still to go on this machine."""
        return max(self.recorded_total - self.recorded_done, 0.0) * self.factor


def run_check(check: Check, maps: int, pace: Pace, bar, first: int = 0, returns=None):
    """`check`'s policy on maps first..maps−1 in CHUNKs, the bar and the pace moved after each
    → its returns on maps 0..maps−1 (`returns`: those of maps 0..first−1, run already)."""
    returns = list(returns or [])
    policy = check.policy()
    for start in range(first, maps, CHUNK):
        n = min(CHUNK, maps - start)
        began = time.perf_counter()
        result = evaluate(policy, check.env, n, 0, device="cpu", start=start)
        pace.add(check.seconds * n / 1000, time.perf_counter() - began)
        returns += result["returns"]
        bar.update(n)
        bar.set_postfix_str(f"{check.label}; about {duration(pace.left())} left")
    return returns


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--maps", type=int, default=200, help="the first N test maps (≤ 1000)")
    args = parser.parse_args(argv)
    if not 1 <= args.maps <= 1000:
        parser.error(f"--maps {args.maps} is not allowed: an integer in [1, 1000]")
    todo = checks()
    # calibrate on the fastest approach that is not all overhead (≥ 10 s for 1000 maps)
    todo.insert(0, todo.pop(next((i for i, c in enumerate(todo) if c.seconds >= 10), 0)))
    recorded = sum(c.seconds for c in todo) * args.maps / 1000
    pace = Pace(recorded)
    print(
        f"verify: {len(todo)} approaches of Table 1 on the first {args.maps} of its 1000 "
        f"held-out maps, each map's return against the committed one; nothing in the repo is "
        f"written. Calibrating on {min(CALIBRATION_MAPS, args.maps)} maps of {todo[0].label} ...",
        flush=True,
    )
    bar = tqdm(
        total=len(todo) * args.maps,
        desc="verify",
        unit="map",
        file=sys.stdout,
        bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} maps [{elapsed}] {postfix}",
    )
    start, worst = time.perf_counter(), 0.0
    calibrated = run_check(todo[0], min(CALIBRATION_MAPS, args.maps), pace, bar)
    tqdm.write(
        f"estimate on this machine: {duration(pace.left() + pace.spent)} in all "
        f"({pace.factor:.2f}× the table's recorded {recorded / 60:.1f} min){busy_note()}; "
        "Ctrl-C stops it (nothing to keep: it writes nothing)"
    )
    for i, check in enumerate(todo):
        done = calibrated if i == 0 else []
        returns = run_check(check, args.maps, pace, bar, first=len(done), returns=done)
        delta = compare(returns, check.committed)
        worst = max(worst, delta)
        verdict = "matches map for map" if delta <= TOLERANCE else f"DIFFERS (max Δ {delta:.4f})"
        tqdm.write(
            f"[{i + 1}/{len(todo)}] {check.label:34s} {np.mean(returns):7.2f} "
            f"(committed {np.mean(check.committed[: args.maps]):7.2f}): {verdict}"
        )
    bar.close()
    wall = time.perf_counter() - start
    ok = worst <= TOLERANCE
    print(
        f"verify: {len(todo)} approaches × {args.maps} maps in {wall / 60:.1f} min: "
        + ("every map's return matches the committed one" if ok else f"max Δ {worst:.4f}: FAILED")
        + f" (tolerance {TOLERANCE} nats). The committed Table 1 (results/table.md):\n"
    )
    print((RESULTS / "table.md").read_text())
    return 0 if ok else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ConfigError as err:
        print(f"verify: {err}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print(
            "\nverify: stopped by Ctrl-C; it writes nothing, so nothing was lost", file=sys.stderr
        )
        sys.exit(130)
