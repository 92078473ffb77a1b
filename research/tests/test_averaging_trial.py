"""research/averaging_trial.py: its options are the ones its committed record holds, and the
rl table's levers.md reads that record."""

import json

from research import averaging_trial
from rl_mapping.experiments.learned import AVERAGING, averaging_line
from rl_mapping.runinfo import REPO


def test_the_committed_record_holds_every_option_and_levers_md_reads_it():
    path = REPO / "results" / "rl" / "levers" / "envs32" / AVERAGING
    record = json.loads(path.read_text())
    assert list(record["seed_means"]) == list(averaging_trial.OPTIONS)
    (line,) = averaging_line(path, "envs32")
    assert "last 4, logit ensemble" in line and f"{record['maps']} maps" in line
