"""The one renderer and metadata helper of every page the project writes (the tables of
rl_mapping.experiments, the planners' tuning grids): columns as data, a markdown table of
rows, and a table's tail (its JSON, its page, its provenance). Their figures:
rl_mapping.figures."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rl_mapping.runinfo import provenance, write_json


def fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None or x != x else f"{x:.{digits}f}"


@dataclass(frozen=True)
class Column:
    """One column of a page's table: its header, its cell (from the row and the page's
    context: its meta and what the page derives) and its markdown alignment."""

    header: str
    cell: Callable[[dict, dict], str]
    align: str = "---:"


def markdown_table(
    columns: Sequence[Column],
    rows: Iterable[dict],
    context: dict | None = None,
    line: Callable[[dict], str | None] = lambda row: None,
) -> list[str]:
    """The one renderer of every table's rows: its header, its alignment and one line a row
    (`line`: a row's whole line where it has one of its own, e.g. a planner that cannot run)."""
    ctx = context or {}
    lines = [
        "| " + " | ".join(c.header for c in columns) + " |",
        "|" + "".join(c.align + "|" for c in columns),
    ]
    for row in rows:
        lines.append(line(row) or "| " + " | ".join(c.cell(row, ctx) for c in columns) + " |")
    return lines


def remade_records(meta: dict) -> list[dict]:
    """A table's re-make records (meta.remade: none, one record, or a list of them), each with
    the rows it re-made, why, git and date: → a list, oldest first."""
    remade = meta.get("remade", [])
    return remade if isinstance(remade, list) else [remade]


def remade_note(meta: dict) -> str:
    """The page's "Re-made since: …" sentence (leading space) for a table some of whose rows
    were re-made after it (`remade_records`), else ""."""
    remade = remade_records(meta)
    if not remade:
        return ""
    said = "; ".join(f"{r['rows']} ({r['why']}; git {r['git'][:12]}, {r['date']})" for r in remade)
    return f" Re-made since: {said}."


def publish(out: Path, table: dict, page: str, stem: str = "table") -> None:
    """The one tail of every table's command: <stem>.json (the rows and their meta), <stem>.md
    (its page), and the page on stdout."""
    write_json(out / f"{stem}.json", table)
    (out / f"{stem}.md").write_text(page)
    print(page)


def table_meta(device: str, start: float, **fields: Any) -> dict[str, Any]:
    """Every table's metadata: its own `fields`, then where and when it was made (git, device,
    date: runinfo.provenance) and the command's wall time since `start` (perf_counter)."""
    return {**fields, **provenance(device), "wall_seconds": time.perf_counter() - start}
