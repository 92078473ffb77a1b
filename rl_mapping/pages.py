"""The one renderer and metadata helper of every page the project writes (the tables of
rl_mapping.experiments, the planners' tuning grids): columns as data, a markdown table of
rows, the figure every plot is drawn in, and a table's tail (its JSON, its page, its
provenance)."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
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


@contextmanager
def figure(path: Path, dpi: int = 110, **subplots: Any) -> Iterator[tuple[Any, Any]]:
    """(fig, axes) of plt.subplots(**subplots), drawn off-screen; laid out and saved to
    `path` when the block ends."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(**subplots)
    try:
        yield fig, axes
        fig.tight_layout()
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)


STYLES = ("-", "--", "-.", ":", (0, (1, 3)), (0, (5, 5)), (0, (3, 1, 1, 1)), "-")


def draw_levels(axes: Sequence[Any], rows: list[dict], key: str = "mean") -> None:
    """Each row's `key` as a black level on every one of `axes`, a line style a row."""
    for row, style in zip(rows, STYLES, strict=False):
        for ax in axes:
            ax.axhline(row[key], color="k", ls=style, lw=0.8, label=row["label"])
