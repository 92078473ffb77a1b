"""Pictures of one env: the true map beside the belief, as in the paper's Figure 2.

Left: buildings gray, free cells white; right: occupancy probability from black (0) to green
(1); the drones pink in both.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import eval_episode

PINK = np.array([255, 64, 200], dtype=np.uint8)


def frame(env: MappingEnv, index: int = 0, scale: int = 8, gap: int = 1) -> np.ndarray:
    """`[H, W, 3]` uint8 image of env `index`: true map | belief, each cell `scale` pixels."""
    occupied = env.maps[index].cpu().numpy()
    prob = env.belief[index].cpu().numpy()
    drones = env.episode_of_row(env.pose)[index].tolist()  # every drone of the episode
    truth = np.where(occupied[..., None], 128, 255).astype(np.uint8).repeat(3, -1)
    green = np.zeros((*prob.shape, 3), dtype=np.uint8)
    green[..., 1] = np.round(prob * 255).astype(np.uint8)
    for img in (truth, green):
        for row, col in drones:
            img[row, col] = PINK
    spacer = np.full((prob.shape[0], gap, 3), 40, dtype=np.uint8)
    both = np.concatenate([truth, spacer, green], axis=1)
    return both.repeat(scale, 0).repeat(scale, 1)


def annotated(env: MappingEnv, title: str, returned: float, index: int = 0) -> np.ndarray:
    """`frame` with a header (title, step, return so far) and a legend underneath, for GIFs.
    `[H, W, 3]` uint8."""
    from PIL import Image, ImageDraw

    body = frame(env, index, scale=10)
    width = max(body.shape[1], 420)
    header, footer = 34, 30
    canvas = Image.new("RGB", (width, header + body.shape[0] + footer), (255, 255, 255))
    canvas.paste(Image.fromarray(body), (0, header))
    draw = ImageDraw.Draw(canvas)
    draw.text((4, 2), title, fill=(0, 0, 0))
    draw.text(
        (4, 17), f"step {env.t}/{env.episode_length}   return {returned:.1f} nats", fill=(0, 0, 0)
    )
    y = header + body.shape[0] + 4
    swatches = [
        ((128, 128, 128), "building"),
        (tuple(PINK.tolist()), "drone"),
        ((0, 0, 0), "p=0 (free)"),
        ((0, 128, 0), "p=0.5"),
        ((0, 255, 0), "p=1 (occupied)"),
    ]
    x = 4
    for colour, label in swatches:
        draw.rectangle([x, y + 2, x + 10, y + 12], fill=colour, outline=(0, 0, 0))
        draw.text((x + 14, y + 1), label, fill=(0, 0, 0))
        x += 16 + 7 * len(label)
    draw.text((4, y + 14), "left: true map   right: belief (occupancy probability)", fill=(0, 0, 0))
    return np.asarray(canvas)


def episode_gif(policy, env: MappingEnv, title: str, path, every: int = 2) -> float:
    """Play one episode of `env` (already reset) under `policy`, write an annotated GIF to
    `path`; returns the episode's return."""
    from PIL import Image

    if hasattr(policy, "reset"):
        policy.reset(env)
    total = 0.0
    frames = [annotated(env, title, total)]
    with torch.no_grad():
        while env.t < env.episode_length:
            reward, _ = env.step(policy(env))
            total += float(reward[0])
            if env.t % every == 0 or env.t == env.episode_length:
                frames.append(annotated(env, title, total))
    images = [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=60, loop=0)
    return total


def episode_frames(
    policy, device: str, every: int = 1, env_cfg: EnvConfig | None = None
) -> list[np.ndarray]:
    """Frames of held-out episode 0 under `policy` (map | belief), in `env_cfg` (default:
    the paper's env; an agent that reads extra channels needs its own)."""
    env = MappingEnv(env_cfg or EnvConfig(), 1, device)
    env.reset(seed=0, episodes=[eval_episode(0)])
    if hasattr(policy, "reset"):
        policy.reset(env)
    frames = [frame(env, 0, 10)]
    with torch.no_grad():
        while env.t < env.episode_length:
            env.step(policy(env))
            if env.t % every == 0:
                frames.append(frame(env, 0, 10))
    return frames


def save_gif(frames: list[np.ndarray], path: Path) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=60, loop=0)


def side_by_side(left: list[np.ndarray], right: list[np.ndarray], titles: tuple[str, str]):
    """Two policies' frames of the same episode (`episode_frames`), `left` beside `right`
    under a one-line title each: `[H + 16, W_left + 10 + W_right, 3]` uint8 frames, as many as
    the longer list (the shorter holds its last frame)."""
    from PIL import Image, ImageDraw

    out = []
    for i in range(max(len(left), len(right))):
        a, b = left[min(i, len(left) - 1)], right[min(i, len(right) - 1)]
        height = max(a.shape[0], b.shape[0])
        canvas = Image.new("RGB", (a.shape[1] + 10 + b.shape[1], height + 16), (255, 255, 255))
        canvas.paste(Image.fromarray(a), (0, 16))
        canvas.paste(Image.fromarray(b), (a.shape[1] + 10, 16))
        draw = ImageDraw.Draw(canvas)
        draw.text((2, 2), titles[0], fill=(0, 0, 0))
        draw.text((a.shape[1] + 12, 2), titles[1], fill=(0, 0, 0))
        out.append(np.asarray(canvas))
    return out
