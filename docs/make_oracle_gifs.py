"""Animated GIFs of one oracle episode per manipulator task, shown in the README.

    python docs/make_oracle_gifs.py [--robot I-test-0000] [--seed 0] [--out docs]

writes `oracle_reacher.gif` (hcp_bench/Reacher-v0) and `oracle_peg.gif`
(hcp_bench/PegInsertion-v0, fixed hole): the oracle (`hcp_bench.control.OracleController`)
drives the robot in `mode="eval"` (the episode ends at the first success), and every
FRAME_STRIDE-th control step is one frame of WIDTH x HEIGHT pixels, captioned with the step and
the distance to the goal (the green sphere, of the success radius). About half a minute.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium
import numpy as np
from PIL import Image, ImageDraw, ImageFont

import hcp_bench  # noqa: F401  (registers the env ids)
from hcp_bench.control import OracleController

TASKS = {
    "reacher": ("hcp_bench/Reacher-v0", {}),
    "peg": ("hcp_bench/PegInsertion-v0", {"hole": "fixed"}),
}
WIDTH, HEIGHT = 320, 240
FRAME_STRIDE = 2
"""Control steps per frame; each frame lasts as long as its steps, so the GIFs play in real time."""
HOLD_LAST_MS = 1500
"""How long the last frame stays before the GIF loops."""


def episode_frames(env_id: str, kwargs: dict, robot: str, seed: int) -> tuple[list[Image.Image], int, bool]:
    """The captioned frames of one oracle episode, milliseconds per frame, and whether it succeeded."""
    env = gymnasium.make(
        env_id, robot=robot, mode="eval", render_mode="rgb_array", width=WIDTH, height=HEIGHT, **kwargs
    )
    oracle = OracleController(env)
    observation, info = env.reset(seed=seed)
    frames = [_captioned(env.render(), f"{robot}  step 0", info["distance"])]
    step, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        observation, _, terminated, truncated, info = env.step(oracle.act(observation))
        step += 1
        if step % FRAME_STRIDE == 0 or terminated or truncated:
            frames.append(_captioned(env.render(), f"{robot}  step {step}", info["distance"]))
    frame_ms = round(1000 * FRAME_STRIDE * env.unwrapped.physics.control_period)
    env.close()
    return frames, frame_ms, bool(info["is_success"])


def _captioned(rgb: np.ndarray, text: str, distance: float) -> Image.Image:
    image = Image.fromarray(rgb)
    try:
        font = ImageFont.load_default(size=14)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    draw = ImageDraw.Draw(image)
    draw.rectangle((0, 0, image.width, 21), fill=(255, 255, 255))
    draw.text((6, 3), f"{text}  distance {100 * distance:.1f} cm", fill=(0, 0, 0), font=font)
    return image


def save_gif(frames: list[Image.Image], path: Path, frame_ms: int) -> Path:
    """An endlessly looping GIF, one shared palette, the last frame held HOLD_LAST_MS."""
    palette = frames[-1].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    indexed = [frame.quantize(palette=palette, dither=Image.Dither.NONE) for frame in frames]
    durations = [frame_ms] * (len(frames) - 1) + [HOLD_LAST_MS]
    path.parent.mkdir(parents=True, exist_ok=True)
    indexed[0].save(path, save_all=True, append_images=indexed[1:], duration=durations, loop=0, optimize=True)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="I-test-0000", help="a robot id of the bank")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(Path(__file__).parent), help="output folder")
    args = parser.parse_args()
    for task, (env_id, kwargs) in TASKS.items():
        frames, frame_ms, success = episode_frames(env_id, kwargs, args.robot, args.seed)
        path = save_gif(frames, Path(args.out) / f"oracle_{task}.gif", frame_ms)
        print(f"{path}: {len(frames)} frames, {'success' if success else 'no success'}, {path.stat().st_size} bytes")


if __name__ == "__main__":
    main()
