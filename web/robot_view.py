"""The robot posed from q, and the CoM handle a user drags to test other CoMs."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from web.scene_view import SceneView

#: Drawn size of the CoM handle's gizmo [m].
HANDLE_SCALE = 0.4


class RobotView:
    """Poses the drawn robot and owns the draggable CoM handle (viser transform controls,
    translation only).

    Args:
        scene_view: The drawn scene.
        on_com_drag: Called with the handle's new position, shape (3,) [m], when a user moves it.
    """

    def __init__(self, scene_view: SceneView, on_com_drag: Callable[[np.ndarray], None]) -> None:
        self.scene_view = scene_view
        server = scene_view.server
        self.handle = server.scene.add_transform_controls(
            "/com_handle", scale=HANDLE_SCALE, disable_rotations=True, depth_test=False,
            opacity=0.8,
        )
        self._moving_handle = False

        @self.handle.on_update
        def _(event) -> None:
            if self._moving_handle:
                return
            on_com_drag(np.array(self.handle.position, dtype=float))

    def show(self, q: np.ndarray) -> None:
        """Pose the robot at ``q`` (shape (nq,))."""
        self.scene_view.show_configuration(q)

    def place_handle(self, com: np.ndarray) -> None:
        """Move the CoM handle to ``com`` (shape (3,) [m]) without reporting a drag."""
        self._moving_handle = True
        try:
            self.handle.position = tuple(float(v) for v in com)
        finally:
            self._moving_handle = False

    def set_visible(self, visible: bool) -> None:
        self.scene_view.set_robot_visible(visible)
