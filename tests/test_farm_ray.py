"""terrell.farm on Ray: a local Ray cluster of 2 CPUs (started here, shut down after) renders
the frames one process renders, bit for bit, also when an actor is killed mid-animation."""

from __future__ import annotations

import logging
import os
import signal

import numpy as np
import pytest
from test_farm import FRAMES, MOVING, _assert_identical, _frames

from terrell.animation import animate
from terrell.farm import render_animation

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.ray


@pytest.fixture(scope="module")
def local_cluster():
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    yield
    ray.shutdown()


def test_ray_actors_are_bit_identical_and_survive_a_kill(local_cluster, tmp_path):
    one = tmp_path / "one"
    animate(MOVING, one, linear=True, **FRAMES)
    killed = []

    def on_frame(stats, total):
        if stats.index == 0:  # its actor is then rendering the rest of its run
            os.kill(stats.pid, signal.SIGKILL)
            killed.append(stats.pid)

    out = tmp_path / "ray"
    result = render_animation(
        MOVING, out, workers=2, cluster="ray", linear=True, on_frame=on_frame, **FRAMES
    )
    assert killed and result.restarts == 1
    assert [s.index for s in result.frames] == list(range(10))
    assert all("Ray actor" in s.worker for s in result.frames)
    _assert_identical(_frames(out), _frames(one))
    assert np.isfinite(np.stack(_frames(out))).all()
