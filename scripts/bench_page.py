"""The page `make bench` writes (results/bench.md) from its record (results/bench.json)."""

from __future__ import annotations

from rl_mapping.runinfo import REPO, short_revision


def times(ratio: float) -> str:
    """A speed ratio: one decimal below 10× (where the targets sit), whole numbers above."""
    return f"{ratio:.1f}×" if ratio < 10 else f"{ratio:,.0f}×"


# The env rows' levers, in the table's order: record key → label.
LEVERS = {
    "step_observe_eager": "eager (RL_MAPPING_KERNEL=eager; the default above 8 envs)",
    "step_observe_compiled": "eager under torch.compile (a lever)",
    "step_observe_fused_probe": "one fused compiled kernel (a probe: research/speed_probes.py)",
    "step_observe_one_thread": "one thread (a lever)",
}


def env_lines(r: dict) -> list[str]:
    """The env table: each batch's rates and their ratio to the reference, the levers' rows."""
    ref = r["reference_steps_per_second"]
    lines = [
        "| batch B | step (env-steps/s) | step + observe (env-steps/s) | vs reference "
        "| reset of B episodes |",
        "|---:|---:|---:|---:|---:|",
    ]
    for row in r["env"]:
        ratio = times(row["step_observe"] / ref) if ref else "n/a"
        lines.append(
            f"| {row['batch']:,} | {row['step']:,.0f} | {row['step_observe']:,.0f} | {ratio} "
            f"| {row['reset_seconds'] * 1e3:,.0f} ms |"
        )
    for row in r["env"]:
        for key, lever in LEVERS.items():
            if key in row:
                rate = row[key]
                ratio = times(rate / ref) if ref else "n/a"
                lines.append(f"| {row['batch']:,}, {lever} | | {rate:,.0f} | {ratio} | |")
    if ref:
        lines.append(f"| reference (1 map, Python) | {ref:,.0f} | | 1× | |")
    for name, rate in r.get("env_variants_step_observe_1024", {}).items():
        lines.append(f"| 1,024, {name} | | {rate:,.0f} | {times(rate / ref)} | |")
    return lines


def floor_line(paper: dict, device: str) -> str:
    """The paper profile's floor on this machine: the two batches of 3 learners, each timed
    alone (in the bench's process, whose threads may use every core, so each takes at least
    its time of a core), their work shared perfectly over the cores (the device string's
    "N cores"): a lower bound on the hours of any schedule of the same work."""
    alone = {arch: by_count.get("3") for arch, by_count in paper.items()}
    cores = int(device.split(" cores")[0].rsplit(" ", 1)[-1]) if " cores" in device else 0
    if cores < 1 or None in alone.values() or len(alone) < 2:
        return ""
    shared = min(cores, 3 * len(alone))  # no more cores than learners
    floor = sum(alone.values()) / shared
    hours = floor * 150_000 / 3600
    parts = " and ".join(f"{seconds * 1e3:.1f} ({arch} × 3)" for arch, seconds in alone.items())
    return (
        f"The floor: each batch alone takes {parts} ms an update, so at least that much of a "
        f"core's time; shared perfectly over {shared} cores that is ≥ {floor * 1e3:.1f} ms an "
        "update, "
        f"≈ {hours:.1f} h, "
        + (
            f"so ≤ 3 h needs {hours / 3:.2f}× less work an update."
            if hours > 3
            else "so ≤ 3 h needs the learners' work shared that evenly."
        )
    )


def slice_line(measured: dict, predicted: dict[str, float]) -> str:
    """The measured slice of `make train-paper` beside the prediction of the same run."""
    n, seconds = measured["updates"], measured["update_seconds"]
    parts = [
        f"{arch} {seconds[arch] * 1e3:.1f} ms an update (predicted {predicted[arch] * 1e3:.1f}, "
        f"{seconds[arch] / predicted[arch] - 1:+.0%})"
        for arch in seconds
    ]
    hours = max(seconds.values()) * 150_000 / 3600
    return (
        f"Measured slice (`make bench SLICE={n}`): {n:,} updates of both batches side by side: "
        + "; ".join(parts)
        + f"; at that rate `make train-paper` takes ≈ {hours:.1f} h."
    )


def headline(r: dict) -> str:
    """README's "Fast" line: the one-env and 1,024-env rates against the Python reference and
    the hours `make train-paper` takes, from the same record."""
    ref, rows = r["reference_steps_per_second"], {row["batch"]: row for row in r["env"]}
    side, measured = r.get("paper_side_by_side_update_seconds"), r.get("paper_slice")
    hours = ""
    if measured:
        worst = max(measured["update_seconds"].values()) * 150_000 / 3600
        hours = (
            f"; a {measured['updates']:,}-update slice puts `make train-paper` at ≈ {worst:.1f} h"
        )
    elif side:
        hours = f"; `make train-paper` predicted ≈ {max(side.values()) * 150_000 / 3600:.1f} h"
    return (
        "- **Fast**: all envs live in `[B, …]` tensors stepped in lock-step, with no Python loop "
        "over envs or cells and no host sync in `step`; one env steps and observes "
        f"{times(rows[1]['step_observe'] / ref)} as fast as a per-cell Python reference, 1,024 at "
        f"{times(rows[1024]['step_observe'] / ref)}{hours} (`make bench`, {r['date'][:10]}, "
        f"{r['device']}; [docs/performance.md](docs/performance.md)).\n"
    )


def markdown(r: dict) -> str:
    lines = [
        f"Measured by `make bench` on {r['date']} ({r['device']}, {r['cpu_threads']} threads, "
        f"torch {r['torch']}, git {short_revision(r['git'])}).",
        "",
        *env_lines(r),
    ]
    if any("step_observe_eager" in row for row in r["env"]):
        lines += [
            "",
            "Batches of up to 8 envs with the default options step and observe through one "
            "kernel built ahead of time (rl_mapping/env/fused.py; the same numbers bit for bit); "
            "the eager rows beside them are the same env with RL_MAPPING_KERNEL=eager.",
        ]
    options = r.get("train_options_samples_per_second", {})
    lines += [
        "",
        "| training (16 envs × 20 steps per update) | samples/s | train.compile=true "
        "| train.autocast=bf16 |",
        "|---|---:|---:|---:|",
    ]
    for arch, rate in r["train_samples_per_second"].items():
        cells = [
            f"{options[arch][o]:,.0f} ({options[arch][o] / rate:.2f}×)" if arch in options else "–"
            for o in ("compile", "bf16")
        ]
        lines.append(f"| {arch} | {rate:,.0f} | {cells[0]} | {cells[1]} |")
    m, roof = r["myopic_eval"], r["roofline"]
    fractions = ", ".join(
        f"{arch} {fraction:.0%}" for arch, fraction in roof["train_flop_fraction"].items()
    )
    planners = r.get("planner_eval_seconds", {})
    lines += [
        "",
        f"Evaluation of {m['episodes']} episodes: myopic {m['seconds']:.2f} s "
        f"({m.get('seconds_one_thread', float('nan')):.2f} s with 1 thread)"
        + "".join(f", {name} {sec:.1f} s" for name, sec in planners.items())
        + ".",
        "",
        f"Roofline: float32 copy {roof['copy_bytes_per_second'] / 1e9:.1f} GB/s (read + write), "
        f"matmul {roof['matmul_flops'] / 1e9:.0f} GFLOP/s. Step + observe at B = 1024 writes "
        f"observations at {roof['observe_write_fraction_at_1024']:.0%} of the copy bandwidth "
        f"(`observe` alone: {roof.get('observe_alone_write_fraction_at_1024', float('nan')):.0%}, "
        "the rest is the step's gathers and scatters); "
        f"training reaches this share of the matmul rate: {fractions}.",
    ]
    paper = r.get("paper_update_seconds")
    if paper:
        lines += [
            "",
            "| the paper's setting (1 env per learner, 150,000 updates each) | ms per update "
            "| hours for 150k updates |",
            "|---|---:|---:|",
        ]
        for arch, by_count in paper.items():
            for learners, seconds in by_count.items():
                lines.append(
                    f"| {arch}, {learners} seed(s) in one batch | {seconds * 1e3:.1f} "
                    f"| {seconds * 150_000 / 3600:.1f} |"
                )
        side = r.get("paper_side_by_side_update_seconds", {})
        for arch, seconds in side.items():
            lines.append(
                f"| {arch}, 3 seeds, beside the other arch's 3 (`make train-paper`, 1 thread "
                f"each) | {seconds * 1e3:.1f} | {seconds * 150_000 / 3600:.1f} |"
            )
        if side:
            hours = max(side.values()) * 150_000 / 3600
            lines += [
                "",
                f"`make train-paper` (the paper profile's 6 learners): ≈ {hours:.1f} h here.",
            ]
        floor = floor_line(paper, r["device"])
        if side and floor:
            lines += ["", floor]
        measured = r.get("paper_slice")
        if side and measured:
            lines += ["", slice_line(measured, side)]
    return "\n".join(lines + recipe_lines(r.get("reward_recipe"))) + "\n"


def recipe_lines(sec: dict | None) -> list[str]:
    """The reward recipe's section (scripts/bench_recipe.py), measured in its own run."""
    if not sec:
        return []
    rates, floor, m = sec["samples_per_second"], sec["floor_fraction"], sec["measured"]
    rows = {
        "full": "ppo_reward, today's path (windows pooled in every epoch)",
        "multiscale": "… + env.observation=multiscale",
        "fast": "… + algo.rollout_values=true (the fast path)",
        "fast_bf16": "… + train.autocast=bf16",
        "v2": "ppo_reward_v2 (3 levels, 60-step rollouts)",
        "v2_fast": "… + algo.rollout_values=true",
        "v2_bf16": "… + train.autocast=bf16",
    }
    lines = [
        "",
        f"The reward recipe, one process, one thread ({m['date']}, {m['device']}, git "
        f"{short_revision(m['git'])}; matmul {sec['matmul_flops_one_thread'] / 1e9:.0f} "
        "GFLOP/s on one thread):",
        "",
        "| recipe path | samples/s | vs today's | share of its fp32 floor |",
        "|---|---:|---:|---:|",
    ]
    for name, label in ((n, label) for n, label in rows.items() if n in rates):
        share = f"{floor[name]:.0%}" if name in floor else ""
        lines.append(
            f"| {label} | {rates[name]:,.0f} | {rates[name] / rates['full']:.2f}× | {share} |"
        )
    pair = " and ".join(f"{x:,.0f}" for x in sec["side_by_side_fast_samples_per_second"])
    return lines + [
        "",
        f"The fast path's floor: {sec['floor_samples_per_second']:,.0f} samples/s; two "
        f"processes side by side (`make train-rl`): {pair} samples/s.",
    ]


if __name__ == "__main__":  # re-render results/bench.md from results/bench.json
    import json

    results = REPO / "results"
    record = json.loads((results / "bench.json").read_text())
    (results / "bench.md").write_text(markdown(record))
    (results / "bench_headline.md").write_text(headline(record))
