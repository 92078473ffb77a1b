"""Every sentence that compares a learned row with the planners, generated from the tables:
`python -m rl_mapping.run.claims` writes results/claims.md (spliced into the README and
docs/findings.md by scripts/readme.py), so no comparison is typed by hand.

A row "beats" another when its 95% CI lies above the other's, "falls below" when it lies
below, and "ties" otherwise; the best planner is the best hand-made row that does not read
the true map.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rl_mapping.learners.acting import acting_options, acting_policy
from rl_mapping.run.planners import best_planner as best_ran
from rl_mapping.run.planners import world
from rl_mapping.run.recipes import label_of
from rl_mapping.runinfo import REPO, provenance, read_json, write_json

RESULTS = REPO / "results"


def verdict(a: dict, b: dict) -> str:
    """How row `a` stands against row `b`, by their 95% CIs of the mean."""
    if a["ci95"][0] > b["ci95"][1]:
        return "beats"
    if a["ci95"][1] < b["ci95"][0]:
        return "falls below"
    return "ties"


def ran(rows: list[dict]) -> list[dict]:
    return [r for r in rows if "mean" in r and not r.get("not_run") and "cannot_run" not in r]


def hand_made(row: dict) -> bool:
    return row["signal"] == "hand-made"


def best_planner(rows: list[dict]) -> dict:
    return best_ran(ran(rows))


SHORT: list[str] = []  # the same comparisons, one clause each (results/claims_short.md)


def sentence(what: str, learned: dict, rows: list[dict], caveat: str = "") -> str:
    """'<what>: <learned> 319.8 (CI …) ties/beats/falls below <best planner> 334.1 (CI …).'"""
    planner = best_planner(rows)

    def show(r: dict) -> str:
        name = label_of(r)
        return f"{name} {r['mean']:.2f} (95% CI {r['ci95'][0]:.1f}–{r['ci95'][1]:.1f})"

    beaten = [
        r["approach"]
        for r in ran(rows)
        if hand_made(r) and "oracle" not in r["approach"] and verdict(learned, r) == "beats"
    ]
    tail = f"; it beats {', '.join(beaten)}" if beaten and beaten != [planner["approach"]] else ""
    SHORT.append(
        f"{what}: {learned['mean']:.1f} {verdict(learned, planner)} {planner['approach']}'s "
        f"{planner['mean']:.1f}" + (" (its students chosen on the test maps)" if caveat else "")
    )
    return (
        f"- **{what}**: {show(learned)} {verdict(learned, planner)} the best planner, "
        f"{show(planner)}{tail}.{caveat}"
    )


def table_claims(results: Path = RESULTS) -> list[str]:
    """One sentence per table (per setting, per number of drones) that has a learned row."""
    lines: list[str] = []
    archs = ("resnet", "cnn", "mlp")  # Table 1's rows carry no signal: its learned rows
    paper = [
        {**r, "signal": "reward" if r["approach"] in archs else "hand-made"}
        for r in read_json(results / "table.json")["rows"]
    ]
    learned = [r for r in ran(paper) if r["approach"] in archs]
    if learned:
        best = max(learned, key=lambda r: r["mean"])
        lines.append(sentence("Table 1 (the paper's A2C)", best, paper))
    rl = read_json(results / "rl" / "table.json")["rows"]
    chosen = next((r for r in rl if r.get("selected")), None)
    if chosen:
        lines.append(sentence("Reward alone (results/rl)", chosen, rl))
    beyond = read_json(results / "beyond" / "table.json")["rows"]
    learned = [r for r in ran(beyond) if not hand_made(r)]
    if learned:  # the first row is the table's headline
        on_test = any(r.get("selected_on") == 0 for r in learned)
        picked = " The students under it were chosen on the test maps." if on_test else ""
        what = f"Beyond ({learned[0]['signal'].replace('+', ' + ')}, a hybrid)"
        lines.append(sentence(what, learned[0], beyond, picked))
    settings = read_json(results / "settings" / "table.json")
    for name in settings["meta"]["settings"]:
        rows = [r for r in settings["rows"] if r["setting"] == name]
        learned_rows = [r for r in ran(rows) if not hand_made(r)]
        if learned_rows:
            lines.append(sentence(f"Setting {name}", learned_rows[0], rows))
    return lines


def multiagent_claims(results: Path = RESULTS) -> list[str]:
    """Per number of drones: the learned team row against the best planner there."""
    record: dict[str, Any] = read_json(results / "multiagent.json")
    lines = []
    for i, d in enumerate(record["meta"]["agents"]):
        rows = [
            {"approach": name, **cells[i], "signal": "learned" if name == "mlp" else "hand-made"}
            for name, cells in record["rows"].items()
            if cells[i] is not None and "table" not in cells[i]  # a cell read from another
        ]  # table (multiagent.round_two_cells) is claimed in that table's own sentence
        learned = [r for r in rows if r["approach"] == "mlp"]
        if learned:
            lines.append(
                sentence(f"{d} drone{'s' if d > 1 else ''} (multiagent)", learned[0], rows)
            )
    return lines


def markdown(results: Path = RESULTS) -> str:
    head = (
        "Generated by `python -m rl_mapping.run.claims` from the committed tables (each "
        "learned row against the best planner that does not read the true map, by 95% CIs):"
    )
    return "\n".join([head, "", *table_claims(results), *multiagent_claims(results)]) + "\n"


def short() -> str:
    """One line: each table's best learned row against its best planner (for the README)."""
    SHORT.clear()
    markdown()
    return (
        "Each learned row against the best planner of its table (95% CIs; "
        "[results/claims.md](results/claims.md), `python -m rl_mapping.run.claims`): "
        + "; ".join(SHORT)
        + ".\n"
    )


def kept_record(path: Path, settings: list[str], only: tuple[str, ...], maps: int) -> dict:
    """The fresh-maps record at `path` whose settings other than `only` a re-run of `only`
    keeps as made, refused unless it holds every one of them on `maps` maps; {} without
    `only` (every setting re-run)."""
    if not only:
        return {}
    earlier = read_json(path)
    if earlier.get("maps") != maps:
        raise SystemExit(
            f"--settings keeps the rest of {path}: it needs --maps {earlier.get('maps')}"
        )
    if missing := [s for s in settings if s not in only and s not in earlier["settings"]]:
        raise SystemExit(f"--settings keeps the rest of {path}: it has no {missing}; name them too")
    return earlier


def fresh_maps(
    name: str,
    seed: int,
    maps: int = 1000,
    planners: int = 3,
    device: str = "cpu",
    out_dir: Path | None = None,
    only: tuple[str, ...] = (),
) -> dict:
    """The committed table `name` (rl, settings) re-run on map set `seed`, one the project
    never chose anything on: each setting's selected learned row (its shipped agents, acting
    as the row acts) beside its `planners` best hand-made rows that do not read the true map
    (their tuned configs), each on the same `maps` maps, with the verdict by 95% CIs. Writes
    results/<name>/fresh_maps_<seed>.json (or into `out_dir`):
    `python -m rl_mapping.run.claims --fresh-maps SEED --table NAME`. `only`: re-run these
    settings, the others kept from the record there, each with the git and date it was made."""
    from rl_mapping.eval_config import PolicyConfig
    from rl_mapping.learners.loading import load_agent
    from rl_mapping.policies.evaluation import evaluate, pooled
    from rl_mapping.policies.registry import make_policy
    from rl_mapping.run.recipes import recipe

    rows = read_json(RESULTS / name / "table.json")["rows"]
    out: dict[str, Any] = {"table": name, "eval_seed": seed, "maps": maps, "settings": {}}
    path = (out_dir or RESULTS / name) / f"fresh_maps_{seed}.json"
    settings = list(dict.fromkeys(r.get("setting", "paper") for r in rows))
    if unknown := sorted(set(only) - set(settings)):
        raise SystemExit(f"--settings {unknown}: not in the {name} table; one of {settings}")
    earlier = kept_record(path, settings, only, maps)
    for setting in settings:
        if only and setting not in only:  # kept as made
            made = {k: earlier[k] for k in ("git", "date")}
            out["settings"][setting] = {"made": made, **earlier["settings"][setting]}
            continue
        here = [r for r in ran(rows) if r.get("setting", "paper") == setting]
        learned = next(r for r in here if r.get("selected"))
        suffix = acting_options(learned["temperature"])["suffix"]
        name_of = learned["approach"].removesuffix(suffix)
        env = recipe(name_of).env
        results = []
        for s in range(learned["seeds"]):
            net, _, _ = load_agent(str(REPO / "models" / name_of / f"seed{s}"), env, device)
            policy = acting_policy(net, learned["temperature"])
            desc = f"{learned['approach']} seed {s} (maps of seed {seed})"
            results.append(
                evaluate(policy, env, maps, seed, device=device, progress=True, desc=desc)
            )
        fresh = [{"approach": learned["approach"], "signal": learned["signal"], **pooled(results)}]
        hand = sorted(
            (r for r in here if hand_made(r) and "oracle" not in r["approach"]),
            key=lambda r: -r["mean"],
        )[:planners]
        for row in hand:
            config = PolicyConfig(**row["policy_config"])
            desc = f"{row['approach']} (maps of seed {seed})"
            result = evaluate(
                make_policy(config.name, config),
                world(env),
                maps,
                seed,
                device=device,
                progress=True,
                desc=desc,
            )
            fresh.append({"approach": row["approach"], "signal": "hand-made", **pooled([result])})
        best = max(fresh[1:], key=lambda r: r["mean"])
        out["settings"][setting] = {
            "rows": [{k: v for k, v in r.items() if k != "returns"} for r in fresh],
            "verdict": f"{fresh[0]['approach']} {verdict(fresh[0], best)} {best['approach']} "
            f"({fresh[0]['mean']:.2f} against {best['mean']:.2f}, {maps} maps of seed {seed})",
        }
        print(out["settings"][setting]["verdict"], flush=True)
    out.update(provenance(device))
    write_json(path, out)
    return out


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="the claims from the committed tables")
    parser.add_argument("--fresh-maps", type=int, default=None, metavar="SEED")
    parser.add_argument("--table", default="rl", choices=("rl", "settings"))
    parser.add_argument("--maps", type=int, default=1000)
    parser.add_argument("--settings", nargs="+", default=(), help="with --fresh-maps: only these")
    args = parser.parse_args()
    if args.fresh_maps is not None:
        fresh_maps(args.table, args.fresh_maps, args.maps, only=tuple(args.settings))
        raise SystemExit(0)
    (RESULTS / "claims.md").write_text(markdown())
    (RESULTS / "claims_short.md").write_text(short())
    print(markdown())
