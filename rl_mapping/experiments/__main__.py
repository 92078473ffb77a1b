"""`make reproduce-table PROFILE=<profile>`: every table's command line.

`python -m rl_mapping.experiments --profile P [--train 0|1] [--seeds N] [--ship 1] [--publish 1]`
parses the flags, refuses those a profile would ignore (one line each), says what it will do,
and runs the profile: Table 1 and its smaller budgets (paper, quick, smoke: `reproduce`), the
rl and settings tables (`learned`, one runner for both specs) and beyond's (`beyond`). The
profiles are siblings: none imports another; this front door imports them all.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from functools import partial
from pathlib import Path

from rl_mapping.experiments import beyond, learned, reproduce
from rl_mapping.experiments.reproduce import TABLE_ARCHS
from rl_mapping.hardware import resolve_device

# Each profile's table (the paper's budgets, conf/table/paper.yaml, are reproduce's); every
# learned-against-planners spec in conf/table/ (rl, settings, …) is a profile of its own.
MAINS: dict[str, Callable[[argparse.Namespace, str], None]] = {
    "paper": reproduce.main,
    "quick": reproduce.main,
    "smoke": reproduce.main,
    "beyond": beyond.main,
    **{name: partial(learned.main, name) for name in learned.TABLES},
}
PROFILES = list(MAINS)
OWN = ("beyond", *learned.TABLES)  # profiles with their own tables and recipes
DEFAULT_SEEDS = {"paper": 3, **dict.fromkeys(OWN, 3)}


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--profile", default="paper", choices=PROFILES)
    parser.add_argument(
        "--seeds", type=int, default=None, help="training seeds (default: 3 paper/beyond, else 1)"
    )
    parser.add_argument(
        "--train", type=int, default=1, choices=(0, 1), help="0: use the shipped checkpoints"
    )
    parser.add_argument("--device", default="auto")
    parser.add_argument(
        "--out",
        default=None,
        help="default: outputs/tables/<profile>; with --publish 1 the committed pages, "
        "results (paper) or results/<profile>",
    )
    parser.add_argument(
        "--publish",
        type=int,
        default=0,
        choices=(0, 1),
        help="1: rewrite the committed pages in results/ (a maintainer's flag, PUBLISH=1)",
    )
    parser.add_argument("--root", default="outputs/reproduce")
    parser.add_argument(
        "--maze", type=int, default=0, choices=(0, 1), help="1: add the maze-prior table"
    )
    parser.add_argument(
        "--ship",
        type=int,
        default=0,
        choices=(0, 1),
        help="1: export the trained runs' weights and eval.json to models/<arch>/seed<s>/ "
        "(what --train 0 evaluates); paper and beyond profiles only",
    )
    parser.add_argument(
        "--train-only",
        default=None,
        choices=TABLE_ARCHS,
        help="train (or finish) this architecture's seeds into the run cache and stop, writing "
        "no table: `make train-paper` runs one such process per architecture side by side",
    )
    args = parser.parse_args()
    if args.out is None:
        committed = "results" if args.profile == "paper" else f"results/{args.profile}"
        args.out = committed if args.publish else f"outputs/tables/{args.profile}"
    if args.seeds is None:
        args.seeds = DEFAULT_SEEDS.get(args.profile, 1)
    if args.seeds < 1:
        raise SystemExit(f"SEEDS={args.seeds} is not allowed: an integer >= 1")
    if args.maze and args.profile in OWN:
        raise SystemExit(
            f"MAZE=1 with PROFILE={args.profile} is not allowed: the maze-prior table is Table "
            "1's (PROFILE=paper|quick|smoke); PROFILE=settings has the maze setting"
        )
    if args.train_only and args.profile in OWN:
        raise SystemExit(
            f"--train-only {args.train_only} with --profile {args.profile} is not allowed: it "
            "trains Table 1's architectures (paper|quick|smoke); train a recipe's seed with "
            "`python train.py +experiment=<recipe> seed=S`"
        )
    if args.ship and (args.profile not in ("paper", *OWN) or not args.train):
        shippable = "|".join(("paper", *OWN))
        raise SystemExit(
            f"SHIP=1 with PROFILE={args.profile} TRAIN={args.train} is not allowed: "
            f"models/ ships the trained runs of PROFILE={shippable} (TRAIN=1)"
        )
    return args


def announce(args) -> None:
    """Before any work: what the command will do and how long its committed table took to
    make (and where), with a note when this machine is busy."""
    from rl_mapping.runinfo import REPO, busy_note, duration, read_json

    committed = REPO / ("results" if args.profile == "paper" else f"results/{args.profile}")
    what = "trains what is not cached, then evaluates" if args.train else "evaluates"
    line = f"reproduce-table PROFILE={args.profile} TRAIN={args.train}: {what} every row"
    line += f" into {args.out}"
    table = committed / "table.json"
    if table.is_file():
        meta = read_json(table).get("meta", {})
        if meta.get("wall_seconds"):
            line += (
                f"; the committed table took {duration(meta['wall_seconds'])} to make "
                f"({meta.get('device', '?')}, {'trained' if meta.get('trained') else 'evaluated'}"
                ", cached runs reused)"
            )
    print(line + busy_note() + "; Ctrl-C stops it, keeping every finished evaluation", flush=True)


def remove_empty(folder: Path) -> None:
    """An output folder a stopped command made and never wrote into is not left behind."""
    try:
        folder.rmdir()  # only if empty
    except OSError:
        pass


def main(args: argparse.Namespace) -> None:
    """Run `args.profile`'s table."""
    MAINS[args.profile](args, resolve_device(args.device))


if __name__ == "__main__":
    from rl_mapping.run.runs import exit_codes

    with exit_codes():  # a stop by signal: one line, exit 128 + signal, checkpoints kept
        cli_args = parse_args()
        announce(cli_args)
        try:
            main(cli_args)
        except KeyboardInterrupt:
            remove_empty(Path(cli_args.out))
            raise
