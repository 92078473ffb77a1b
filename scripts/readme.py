"""Splice generated results into README.md, docs/ and results/README.md:
`python -m scripts.readme` (run by `make reproduce-table PUBLISH=1`, `make multiagent` and
`make bench`). Each block between
`<!-- BEGIN name -->` and `<!-- END name -->` is replaced by the file it names, so no number
in either page is typed by hand."""

from __future__ import annotations

import re

from rl_mapping.runinfo import REPO

ROOT = REPO
# page → {block name → generated file}
BLOCKS = {
    "README.md": {
        "bench-headline": "results/bench_headline.md",
        "table": "results/table.json",  # rendered without its second table (tables.py)
        "rl-table": "results/rl/table.md",
        "beyond-summary": "results/beyond/summary.md",
        "claims": "results/claims_short.md",
    },
    "docs/findings.md": {
        "claims": "results/claims.md",
        "beyond-table": "results/beyond/table.md",
        "ablations": "results/ablations.md",
    },
    "docs/performance.md": {"bench": "results/bench.md"},
    "results/rl/README.md": {"rl-levers": "results/rl/levers.md"},
    "results/settings/README.md": {"settings-table": "results/settings/table.md"},
    "results/README.md": {
        "quick-table": "results/quick/table.md",
        "maze-table": "results/maze_table.md",
        "multiagent": "results/multiagent.md",
        "multiagent-range": "results/multiagent_range.md",
        "external-planners": "results/external_planners.md",
    },
}


def splice(text: str, name: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", re.S)
    return pattern.sub(lambda m: m.group(1) + body.rstrip() + "\n" + m.group(2), text)


def rendered(path) -> str:
    """A block's text: a page as it is, or a table's JSON as its page without the detail."""
    if path.suffix == ".json":
        import json

        from rl_mapping.experiments.tables import table_markdown

        return table_markdown(json.loads(path.read_text()), detail=False)
    return path.read_text()


def main() -> None:
    for page, blocks in BLOCKS.items():
        readme = ROOT / page
        text = readme.read_text()
        for name, source in blocks.items():
            path = ROOT / source
            if path.is_file():
                text = splice(text, name, rendered(path))
        readme.write_text(text)


if __name__ == "__main__":
    main()
