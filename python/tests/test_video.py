"""Gymnasium's RecordVideo on both environments: an episode becomes an mp4 of changing frames."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.wrappers import RecordVideo

import hammer_gym  # noqa: F401  (registers the environments)


@pytest.mark.parametrize("env_id", ["hammer_gym/FR3Hammer-v0", "hammer_gym/FR3HammerPulse-v0"])
def test_record_video_writes_an_episode(tmp_path: Path, env_id: str) -> None:
    env = RecordVideo(
        gymnasium.make(env_id, render_mode="rgb_array"),
        video_folder=str(tmp_path),
        episode_trigger=lambda _: True,
        disable_logger=True,
    )
    env.reset(seed=0)
    env.action_space.seed(0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()  # type: ignore[no-untyped-call]  # RecordVideo.close is untyped
    videos = list(tmp_path.glob("*.mp4"))
    assert len(videos) == 1, videos
    assert videos[0].stat().st_size > 1000


def test_frames_move_during_the_strike() -> None:
    env = gymnasium.make("hammer_gym/FR3Hammer-v0", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(30):
        env.step(np.zeros(1, dtype=np.float32))
    later = env.render()
    assert isinstance(first, np.ndarray) and isinstance(later, np.ndarray)
    assert first.shape == later.shape == (240, 320, 3) and first.dtype == np.uint8
    assert np.any(first != later), "the arm moves between the window's start and the impact"
    env.close()
