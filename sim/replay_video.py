"""Video of a replay: frames from PyBullet's software renderer (``ER_TINY_RENDERER``: no GPU,
no window, works on a DIRECT client), written as H.264 MP4 by imageio's ffmpeg plugin."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from sim.errors import SimError

logger = logging.getLogger(__name__)

#: Camera distance from the robot's base [m], height above it [m] and field of view [deg].
CAMERA = (2.6, 0.4, 50.0)


class VideoRecorder:
    """Captures a frame every ``1 / fps`` simulated seconds and writes them to ``path``.

    The camera looks at the robot's base from the side of the ladder (along the rungs, a
    little behind the climber), following the base.

    Args:
        scene: The scene (its first rung gives the ladder's directions).
        simulation: The running ``sim.physics.Simulation``.
        path: The MP4 file to write (its folder must exist).
        fps: Frames per simulated second.
        size: (width, height) [px], each a multiple of 16 (the encoder's block size).
    """

    def __init__(self, scene, simulation, path: str | Path, *, fps: float = 25.0,
                 size: tuple[int, int] = (640, 480)) -> None:
        import imageio.v2 as imageio

        width, height = (int(v) for v in size)
        if width % 16 or height % 16 or width <= 0 or height <= 0:
            raise SimError(f"video size {size!r}: expected positive multiples of 16 px")
        if not fps > 0:
            raise SimError(f"video fps {fps!r}: expected a number > 0")
        self.path = Path(path)
        self.simulation = simulation
        self.size = (width, height)
        self.period = 1.0 / float(fps)
        self.next_time = 0.0
        self.frames = 0
        if scene.rungs:
            axis = np.asarray(scene.rungs[0].axis, dtype=float)
        else:
            axis = np.array([0.0, 1.0, 0.0])
        up = np.array([0.0, 0.0, 1.0])
        toward = np.cross(axis, up)
        ladder = np.asarray(scene.rungs[0].centre if scene.rungs else [1.0, 0.0, 0.0])
        base = simulation.base_pose()[:3, 3]
        if np.dot(ladder - base, toward) < 0:
            toward = -toward
        direction = 0.85 * axis - 0.5 * toward
        self.offset = CAMERA[0] * direction / np.linalg.norm(direction) + CAMERA[1] * up
        try:
            self.writer = imageio.get_writer(str(self.path), fps=float(fps), codec="libx264",
                                             quality=7, macro_block_size=16)
        except Exception as error:  # imageio raises several kinds for a bad path or codec
            raise SimError(f"cannot write the video {self.path}: {error}") from error

    def maybe_capture(self, sim_time: float) -> None:
        """Capture a frame if ``sim_time`` [s] has reached the next frame's time."""
        while sim_time >= self.next_time - 1e-12:
            self.capture()
            self.next_time += self.period

    def capture(self) -> None:
        import pybullet

        client = self.simulation.client
        target = self.simulation.base_pose()[:3, 3]
        eye = target + self.offset
        width, height = self.size
        view = pybullet.computeViewMatrix(eye.tolist(), target.tolist(), [0, 0, 1],
                                          physicsClientId=client)
        projection = pybullet.computeProjectionMatrixFOV(CAMERA[2], width / height, 0.05, 20.0,
                                                         physicsClientId=client)
        _, _, rgba, _, _ = pybullet.getCameraImage(
            width, height, viewMatrix=view, projectionMatrix=projection,
            renderer=pybullet.ER_TINY_RENDERER, physicsClientId=client)
        frame = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]
        self.writer.append_data(frame)
        self.frames += 1

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
            logger.info("video: %d frames written to %s", self.frames, self.path)
