"""rl_mapping/checkpoint.py: which checkpoint a run dir means, and a broken one said aloud."""

import pytest
import torch

from rl_mapping import checkpoint


def save_at(folder, name: str, episode: int) -> None:
    checkpoint.save(folder / checkpoint.CHECKPOINT_DIR / name, {"episode": episode, "update": 0})


def test_a_run_dir_means_its_final_checkpoint(tmp_path):
    (tmp_path / checkpoint.CHECKPOINT_DIR).mkdir()
    save_at(tmp_path, "episode_000000008.pt", 8)
    save_at(tmp_path, checkpoint.FINAL, 16)
    assert checkpoint.resolve(tmp_path).name == checkpoint.FINAL


def test_a_truncated_final_checkpoint_is_an_error_not_an_older_one_in_silence(tmp_path):
    (tmp_path / checkpoint.CHECKPOINT_DIR).mkdir()
    save_at(tmp_path, "episode_000000008.pt", 8)
    save_at(tmp_path, checkpoint.FINAL, 16)
    final = tmp_path / checkpoint.CHECKPOINT_DIR / checkpoint.FINAL
    final.write_bytes(final.read_bytes()[:40])  # cut short, as by a full disk
    with pytest.raises(checkpoint.CheckpointError, match=r"final.pt is unreadable.*episode_0+8"):
        checkpoint.resolve(tmp_path)
    older = tmp_path / checkpoint.CHECKPOINT_DIR / "episode_000000008.pt"
    assert checkpoint.resolve(older) == older  # named by its path, it is used
    assert torch.load(older)["episode"] == 8
