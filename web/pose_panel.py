"""The pose-editing panel: one joint at a time on a slider within its limits, the CoM handle's
reset, and the robot's visibility."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from scenes import Scene


class PosePanel:
    """GUI controls that edit the shown pose.

    Args:
        server: The caller's ``viser.ViserServer``.
        scene: The scene (its robot's joints and limits).
        on_joint: Called with (joint name, value [rad or m]) when the slider moves.
        on_reset_com: Called when the CoM handle should return to the pose's CoM.
        on_visible: Called with the robot's visibility.
        on_opacity: Called with the robot's opacity (0-1).
        opacity: The robot's opacity at start.
    """

    def __init__(self, server, scene: Scene, *, on_joint: Callable[[str, float], None],
                 on_reset_com: Callable[[], None], on_visible: Callable[[bool], None],
                 on_opacity: Callable[[float], None], opacity: float = 1.0) -> None:
        robot = scene.robot
        self._scene = scene
        self._updating = False
        self.joint_names = tuple(robot.joint_names)
        first = self.joint_names[0]
        low, high = self._limits(first)
        with server.gui.add_folder("Edit pose"):
            server.gui.add_markdown(
                "Drag the gizmo at the CoM to test another CoM with the same contacts, or move "
                "one joint: contacts, CoM and verdicts follow."
            )
            self.joint = server.gui.add_dropdown("joint", self.joint_names, initial_value=first)
            self.value = server.gui.add_slider("angle [rad]", min=low, max=high, step=0.005,
                                               initial_value=float(np.clip(0.0, low, high)))
            self.reset = server.gui.add_button("CoM back to the pose's CoM")
            self.visible = server.gui.add_checkbox("show robot", initial_value=True)
            self.opacity = server.gui.add_slider("robot opacity", min=0.1, max=1.0, step=0.05,
                                                 initial_value=opacity)

        @self.joint.on_update
        def _(event) -> None:
            if not self._updating:
                self._select(str(self.joint.value))

        @self.value.on_update
        def _(event) -> None:
            if not self._updating:
                on_joint(str(self.joint.value), float(self.value.value))

        @self.reset.on_click
        def _(event) -> None:
            on_reset_com()

        @self.visible.on_update
        def _(event) -> None:
            on_visible(bool(self.visible.value))

        @self.opacity.on_update
        def _(event) -> None:
            on_opacity(float(self.opacity.value))

        self._q: np.ndarray | None = None

    def _limits(self, joint: str) -> tuple[float, float]:
        model = self._scene.model
        index = self._scene.robot.joint_q_index(joint)
        return float(model.lowerPositionLimit[index]), float(model.upperPositionLimit[index])

    def _select(self, joint: str) -> None:
        low, high = self._limits(joint)
        value = 0.0 if self._q is None else float(self._q[self._scene.robot.joint_q_index(joint)])
        self._updating = True
        try:
            # Widen first so that the new value always fits, then set the joint's own limits.
            self.value.min = min(low, float(self.value.min))
            self.value.max = max(high, float(self.value.max))
            self.value.value = float(np.clip(value, low, high))
            self.value.min, self.value.max = low, high
        finally:
            self._updating = False

    def show_configuration(self, q: np.ndarray) -> None:
        """Follow the shown pose: the slider shows the selected joint's value in ``q``."""
        self._q = np.array(q, dtype=float)
        self._select(str(self.joint.value))
