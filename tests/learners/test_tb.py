"""learners/tb.py: the run's settings flattened for TensorBoard, and the scalars it writes."""

from rl_mapping.learners.tb import Logger, flatten


def test_nested_settings_flatten_to_dotted_keys():
    tree = {"train": {"lr": 1e-4, "gae": {"lambda": 0.95}}, "seed": 0}
    assert flatten(tree) == {"train.lr": 1e-4, "train.gae.lambda": 0.95, "seed": 0}
    assert flatten({}) == {}


def test_the_logger_writes_its_scalars_where_tensorboard_reads_them(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    log = Logger(tmp_path, {"train": {"lr": 1e-4}})
    for step, value in enumerate((1.0, 2.0, 4.0)):
        log.scalar("charts/episode_return", value, step)
    log.close()
    events = EventAccumulator(str(tmp_path))
    events.Reload()
    written = [(e.step, e.value) for e in events.Scalars("charts/episode_return")]
    assert written == [(0, 1.0), (1, 2.0), (2, 4.0)]
