"""Contacts, friction pyramids, supporting forces, the CoM, its vertical projection and the
feasible CoM polygon of one :class:`web.evaluation.PoseEvaluation`, as viser nodes under
``/support``."""

from __future__ import annotations

import numpy as np

from stability import edge_directions
from web.evaluation import PoseEvaluation

#: Force arrows: length per newton [m/N] (1 mm per N: a 500 N foot force is 0.5 m long).
FORCE_SCALE = 0.001
#: Drawn length of each friction pyramid edge [m].
PYRAMID_LENGTH = 0.06

STABLE_COLOR = (40, 170, 60)
UNSTABLE_COLOR = (215, 45, 35)
NEUTRAL_COLOR = (130, 130, 130)
CONTACT_COLOR = (120, 20, 120)
PYRAMID_COLOR = (230, 120, 0)
FORCE_COLOR = (220, 30, 160)
REGION_COLOR = (0, 170, 200)


def verdict_color(status: str):
    """RGB of a verdict status (see :data:`web.evaluation.STATUSES`)."""
    return {"stable": STABLE_COLOR, "unstable": UNSTABLE_COLOR}.get(status, NEUTRAL_COLOR)


def pyramid_segments(positions: np.ndarray, normals: np.ndarray, mu: np.ndarray,
                     *, edges: int = 4, length: float = PYRAMID_LENGTH) -> np.ndarray:
    """Line segments drawing each contact's friction pyramid: the ``edges`` edges from the
    contact point and the ring joining their ends; shape (n * 2 * edges, 2, 3) [m]."""
    directions = edge_directions(normals, mu, edges)  # (n, edges, 3), n + mu b_j
    directions = directions / np.linalg.norm(directions, axis=2, keepdims=True)
    tips = positions[:, None, :] + length * directions
    spokes = np.stack([np.broadcast_to(positions[:, None, :], tips.shape), tips], axis=2)
    ring = np.stack([tips, np.roll(tips, -1, axis=1)], axis=2)
    return np.concatenate([spokes, ring], axis=1).reshape(-1, 2, 3)


def force_segments(positions: np.ndarray, forces: np.ndarray,
                   scale: float = FORCE_SCALE, minimum: float = 1.0) -> np.ndarray:
    """Arrows from each contact point along its force, ``scale`` [m/N] long per newton, for
    the forces of at least ``minimum`` [N]; shape (k, 2, 3) [m]."""
    keep = np.linalg.norm(forces, axis=1) >= minimum
    starts = positions[keep]
    return np.stack([starts, starts + scale * forces[keep]], axis=1)


class ContactView:
    """The support drawing, redrawn by :meth:`show` for each evaluation.

    Args:
        server: The caller's ``viser.ViserServer``.
        ground_height: Height the CoM's vertical projection is drawn down to [m].
        force_scale: Arrow length per newton [m/N].
    """

    def __init__(self, server, *, ground_height: float = 0.0,
                 force_scale: float = FORCE_SCALE) -> None:
        self.server = server
        self.ground_height = float(ground_height)
        self.force_scale = float(force_scale)
        self._com = server.scene.add_icosphere("/support/com", radius=0.035,
                                               color=NEUTRAL_COLOR, subdivisions=2,
                                               cast_shadow=False, receive_shadow=False)
        self._foot = server.scene.add_icosphere("/support/com_ground", radius=0.02,
                                                color=NEUTRAL_COLOR, subdivisions=1,
                                                cast_shadow=False, receive_shadow=False)
        self._nodes: dict[str, object] = {}

    def _replace(self, name: str, make) -> None:
        old = self._nodes.pop(name, None)
        if old is not None:
            old.remove()
        node = make()
        if node is not None:
            self._nodes[name] = node

    def clear(self) -> None:
        """Remove the contacts, pyramids, forces and polygon (keeps the CoM markers)."""
        for node in self._nodes.values():
            node.remove()
        self._nodes.clear()

    def show(self, evaluation: PoseEvaluation | None, com=None) -> None:
        """Draw ``evaluation`` (or only the CoM at ``com`` when it is None: no contacts)."""
        scene = self.server.scene
        com = np.asarray(evaluation.com if evaluation is not None else com, dtype=float)
        status = evaluation.lp.status if evaluation is not None else "failed"
        color = verdict_color(status)
        with self.server.atomic():
            self._com.position = tuple(com)
            self._com.color = color
            self._foot.position = (float(com[0]), float(com[1]), self.ground_height)
            self._foot.color = color
            drop = np.array([[com, [com[0], com[1], self.ground_height]]])
            self._replace("projection", lambda: scene.add_line_segments(
                "/support/projection", drop, color, thickness=0.006))
            if evaluation is None or not evaluation.contacts:
                for name in ("contacts", "pyramids", "forces", "region"):
                    self._replace(name, lambda: None)
                return
            positions = np.array([c.position for c in evaluation.contacts])
            normals = np.array([c.normal for c in evaluation.contacts])
            mu = np.array([c.mu for c in evaluation.contacts])
            self._replace("contacts", lambda: scene.add_point_cloud(
                "/support/contacts", positions, CONTACT_COLOR, point_size=0.018,
                point_shape="circle", precision="float32"))
            self._replace("pyramids", lambda: scene.add_line_segments(
                "/support/pyramids", pyramid_segments(positions, normals, mu), PYRAMID_COLOR,
                thickness=0.003))
            arrows = (None if evaluation.forces is None
                      else force_segments(positions, evaluation.forces, self.force_scale))
            self._replace("forces", lambda: None if arrows is None or len(arrows) == 0
                          else scene.add_arrows("/support/forces", arrows, FORCE_COLOR,
                                                shaft_radius=0.008, head_radius=0.02,
                                                head_length=0.03))
            polygon = evaluation.region_polygon
            if polygon is None or len(polygon) < 2:
                self._replace("region", lambda: None)
            else:
                loop = np.stack([polygon, np.roll(polygon, -1, axis=0)], axis=1)
                self._replace("region", lambda: scene.add_line_segments(
                    "/support/region", loop, REGION_COLOR, thickness=0.008))
