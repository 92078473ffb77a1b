"""results/bench.md from its record: the committed bench.json renders, with the levers' rows."""

import json

from scripts.bench_page import headline, markdown, times
from tests.helpers import ROOT


def test_the_committed_record_renders_and_a_compiled_row_shows_its_ratio_to_the_reference():
    record = json.loads((ROOT / "results" / "bench.json").read_text())
    page = markdown(record)
    assert page.startswith("Measured by `make bench`") and "reference (1 map, Python)" in page
    record["reference_steps_per_second"] = 1000.0
    record["env"][0] = {
        **record["env"][0],
        "batch": 1,
        "step_observe_compiled": 2500.0,
        "step_observe_one_thread": 1500.0,
        "step_observe_fused_probe": 3100.0,
        "step_observe_eager": 1200.0,
    }
    assert "| 1, eager under torch.compile (a lever) | | 2,500 | 2.5× | |" in markdown(record)
    assert "| 1, one thread (a lever) | | 1,500 | 1.5× | |" in markdown(record)
    assert (
        "| 1, one fused compiled kernel (a probe: research/speed_probes.py) | | 3,100 | 3.1× |"
        in (markdown(record))
    )
    assert "| 1, eager (RL_MAPPING_KERNEL=eager; the default above 8 envs) | | 1,200 | 1.2× |" in (
        markdown(record)
    )
    assert "through one kernel built ahead of time" in markdown(record)
    assert times(1.19) == "1.2×" and times(106.4) == "106×"


def test_a_measured_slice_is_shown_beside_the_prediction_of_its_run():
    record = json.loads((ROOT / "results" / "bench.json").read_text())
    record["paper_side_by_side_update_seconds"] = {"mlp": 0.100, "cnn": 0.200}
    record["paper_slice"] = {"updates": 10000, "update_seconds": {"mlp": 0.110, "cnn": 0.190}}
    page = markdown(record)
    assert "mlp 110.0 ms an update (predicted 100.0, +10%)" in page
    assert "cnn 190.0 ms an update (predicted 200.0, -5%)" in page
    assert "takes ≈ 7.9 h" in page  # 150,000 × 0.190 s


def test_the_readme_headline_reads_its_figures_from_the_record():
    record = json.loads((ROOT / "results" / "bench.json").read_text())
    record["reference_steps_per_second"] = 1000.0
    for row in record["env"]:
        row["step_observe"] = {1: 3500.0, 1024: 77_000.0}.get(row["batch"], 1.0)
    record["paper_side_by_side_update_seconds"] = {"mlp": 0.050, "cnn": 0.090}
    record.pop("paper_slice", None)
    line = headline(record)
    assert "one env steps and observes 3.5× as fast" in line and "1,024 at 77×" in line
    assert "`make train-paper` predicted ≈ 3.8 h" in line  # 150,000 × 0.090 s
    record["paper_slice"] = {"updates": 10000, "update_seconds": {"mlp": 0.05, "cnn": 0.072}}
    assert "a 10,000-update slice puts `make train-paper` at ≈ 3.0 h" in headline(record)


def test_the_floor_shares_the_batches_work_over_the_cores():
    record = json.loads((ROOT / "results" / "bench.json").read_text())
    record["paper_update_seconds"] = {"mlp": {"3": 0.060}, "cnn": {"3": 0.120}}
    record["device"] = "AMD EPYC, 2 cores"
    page = markdown(record)
    assert "each batch alone takes 60.0 (mlp × 3) and 120.0 (cnn × 3) ms an update" in page
    assert "over 2 cores that is ≥ 90.0 ms an update, ≈ 3.8 h, so ≤ 3 h needs 1.25× less" in page
    record["paper_update_seconds"] = {"mlp": {"3": 0.040}, "cnn": {"3": 0.080}}
    assert "≥ 60.0 ms an update, ≈ 2.5 h, so ≤ 3 h needs the learners' work shared" in (
        markdown(record)
    )
    record["device"] = "a GPU"  # no core count: no floor
    assert "The floor" not in markdown(record)
