"""Checks of `MappingEnv.reset`'s inputs: each bad value gets an error that names it."""

from __future__ import annotations

from collections.abc import Sequence

import torch


def checked_episodes(episodes: Sequence[int] | torch.Tensor | None, num_envs: int) -> torch.Tensor:
    """`reset`'s episode ids → `[B]` long on the CPU (default 0 … B − 1)."""
    if episodes is None:
        return torch.arange(num_envs)
    episodes = torch.as_tensor(episodes).cpu()
    if episodes.is_floating_point() or episodes.dtype == torch.bool:
        raise ValueError(f"episodes has dtype {episodes.dtype}: expected integers")
    episodes = episodes.long()
    if episodes.shape != (num_envs,):
        raise ValueError(f"episodes has shape {tuple(episodes.shape)}: expected ({num_envs},)")
    if bool((episodes < 0).any()) or bool((episodes >= 2**32).any()):
        raise ValueError("episodes must lie in [0, 2**32)")
    return episodes


def checked_maps(maps: torch.Tensor, num_envs: int, size: int) -> torch.Tensor:
    """`reset`'s true maps → `[B, N, N]` bool (numpy arrays too)."""
    maps = torch.as_tensor(maps)  # numpy arrays too
    if maps.is_meta:
        raise ValueError("maps is a meta tensor (no data): pass real bool maps")
    expected = (num_envs, size, size)
    if tuple(maps.shape) != expected:
        raise ValueError(f"maps has shape {tuple(maps.shape)}: expected {expected}")
    if maps.dtype != torch.bool:
        raise ValueError(f"maps has dtype {maps.dtype}: expected torch.bool")
    return maps


def checked_poses(
    poses: torch.Tensor, maps: torch.Tensor | None, num_envs: int, num_agents: int, size: int
) -> torch.Tensor:
    """`reset`'s start poses → `[B·D, 2]` long (row, col) on free cells of `maps`."""
    rows = num_envs * num_agents
    poses = torch.as_tensor(poses)  # numpy arrays and lists too
    if poses.is_meta:
        raise ValueError("poses is a meta tensor (no data): pass real (row, col) values")
    if tuple(poses.shape) != (rows, 2):
        raise ValueError(
            f"poses has shape {tuple(poses.shape)}: expected ({rows}, 2), one per drone"
        )
    if poses.is_floating_point() or poses.dtype == torch.bool:
        raise ValueError(f"poses has dtype {poses.dtype}: expected integers (row, col)")
    poses = poses.cpu().long()
    if bool((poses < 0).any()) or bool((poses >= size).any()):
        raise ValueError(f"poses must lie in [0, {size - 1}] (row, col)")
    if maps is None:
        raise ValueError("poses given without maps: a drawn map may be occupied there")
    envs = torch.arange(num_envs).repeat_interleave(num_agents)
    on_occupied = maps.cpu()[envs, poses[:, 0], poses[:, 1]]
    if bool(on_occupied.any()):
        b = int(on_occupied.nonzero()[0, 0])
        raise ValueError(f"poses[{b}]={poses[b].tolist()} is on an occupied cell")
    return poses
