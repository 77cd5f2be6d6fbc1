"""The world and the robot in the caller's viser server, with lighting a software renderer can
draw: no environment map, no shadows, one ambient and two directional lights.

Under SwiftShader (a browser without a GPU) viser's default environment map and shadowed lights
stall the first frame for 12-26 s; these lights render it in a few seconds.
"""

from __future__ import annotations

import logging

import numpy as np

from scenes import Scene
from scenes.viser_loader import ViserScene, load_viser, set_configuration

logger = logging.getLogger(__name__)

#: Ambient light intensity [-] (viser's three.js units).
AMBIENT_INTENSITY = 1.2
#: Key and fill directional light intensities [-].
KEY_INTENSITY = 2.0
FILL_INTENSITY = 0.8


def configure_cheap_lighting(server) -> None:
    """Replace viser's environment map and shadowed default lights by three plain lights."""
    server.scene.configure_environment_map(None)
    server.scene.configure_default_lights(enabled=False, cast_shadow=False)
    server.scene.add_light_ambient("/lights/ambient", intensity=AMBIENT_INTENSITY)
    # A directional light shines from its position toward its target (the origin of its
    # parent); place the key light up and in front of the ladder, the fill behind it.
    server.scene.add_light_directional("/lights/key", intensity=KEY_INTENSITY,
                                       cast_shadow=False, position=(3.0, -2.0, 5.0))
    server.scene.add_light_directional("/lights/fill", intensity=FILL_INTENSITY,
                                       cast_shadow=False, position=(-3.0, 2.5, 2.0))


class SceneView:
    """The drawn scene: world, robot nodes (``/scene/robot/<link>``) and the camera's start.

    Args:
        server: A ``viser.ViserServer`` the caller created and owns.
        scene: The scene to draw.
        q: Configuration to show first, shape (nq,); default the standing configuration.
    """

    def __init__(self, server, scene: Scene, q=None) -> None:
        self.server = server
        self.scene = scene
        configure_cheap_lighting(server)
        server.scene.set_up_direction("+z")
        self.drawn: ViserScene = load_viser(scene, server, root="scene", q=q)
        self._aim_camera()

    def _aim_camera(self) -> None:
        """Look at the ladder's lower half from the side and behind the climber."""
        rungs = self.scene.rungs
        if rungs:
            middle = rungs[min(len(rungs) - 1, len(rungs) // 3)].centre
            target = np.array([middle[0] - 0.3, 0.0, max(1.2, middle[2])])
        else:
            target = np.array([0.0, 0.0, 0.9])
        self.server.initial_camera.look_at = tuple(float(v) for v in target)
        self.server.initial_camera.position = tuple(
            float(v) for v in target + np.array([-1.9, -1.7, 0.6]))

    def show_configuration(self, q) -> None:
        """Move the robot to ``q`` (shape (nq,))."""
        set_configuration(self.drawn, self.scene, q)

    def set_robot_opacity(self, opacity: float) -> None:
        """Draw the robot's shapes with ``opacity`` (0-1): below 1 the CoM, the contacts and
        the force arrows inside or under its links show through."""
        value = None if opacity >= 1.0 else float(opacity)
        with self.server.atomic():
            for name, handle in self.drawn.shapes.items():
                if "/robot/" in name:
                    handle.opacity = value

    def set_robot_visible(self, visible: bool) -> None:
        """Show or hide every robot link (the world stays)."""
        with self.server.atomic():
            for link in self.drawn.links.values():
                link.visible = bool(visible)
