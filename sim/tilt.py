"""The paper's forward-tilt experiment (section IV, Fig 5, Table II), reproduced in PyBullet.

The robot stands on flat ground leaning forward at hips and ankles, and pitches both arms
forward by ``theta``, which moves its CoM towards the toes. Bisection in PyBullet finds the
arm angle at which it falls; bisection on each estimator's verdict (``lp``, ``hull``,
``minkowski``, ``cone``, ``zmp``) finds the angle each predicts. The paper's robot fell above
0.560 rad and its CWS predicted 0.546 rad (2.5 %), with no false positive.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np

from scenes import GRAVITY, Scene
from sim.hold import hold_pose
from sim.poses import tilt_pose
from sim.report import Progress, Report, markdown_table, no_progress
from sim.search import bisect
from sim.settings import SimSettings
from stability import evaluate

logger = logging.getLogger(__name__)

METHODS = ("lp", "minkowski", "hull", "cone", "zmp")
FEET = "left_foot=ground,right_foot=ground"


@dataclass(frozen=True)
class TiltConfig:
    """Parameters of the tilt experiment.

    Attributes:
        lean: Forward lean of the legs [rad]. Table II used 9.1 deg; this humanoid's ankle
            sits 3 cm behind its pad's centre, so it leans 11.5 deg to put the limit near the
            paper's (about 0.55 rad), where the CoM still moves quickly with the arm angle.
        shoulder_range: Arm pitch interval searched [rad].
        tolerance: Bisection stops when the bracket is this narrow [rad].
        hold_time: Time each PyBullet trial holds the pose [s].
    """

    lean: float = math.radians(11.5)
    shoulder_range: tuple[float, float] = (0.0, math.pi / 2)
    tolerance: float = 0.005
    hold_time: float = 3.0

    @classmethod
    def quick(cls) -> TiltConfig:
        return cls(tolerance=0.04, hold_time=1.5)


def predicted_limit(scene: Scene, config: TiltConfig, method: str):
    """Bracket of the arm angle [rad] above which ``method`` predicts a fall."""
    stance = scene.parse_stance(FEET)

    def stable(theta: float) -> bool:
        q = tilt_pose(scene, config.lean, theta)
        verdict = evaluate(
            scene.contacts(q, stance),
            scene.center_of_mass(q),
            scene.robot.mass,
            method=method,
            effector_limits=scene.effector_limits(stance),
            gravity=(0.0, 0.0, -GRAVITY),
        )
        return verdict.stable

    low, high = config.shoulder_range
    return bisect(stable, low, high, 1e-4)


def run_tilt(scene: Scene, *, quick: bool = False, progress: Progress = no_progress) -> Report:
    """Run the experiment on a flat-ground scene and return its report."""
    config = TiltConfig.quick() if quick else TiltConfig()
    settings = SimSettings(hold_time=config.hold_time)
    stance = scene.parse_stance(FEET)
    trials: list[dict] = []
    low, high = config.shoulder_range
    expected = 2 + math.ceil(math.log2((high - low) / config.tolerance))

    def held(theta: float) -> bool:
        q = tilt_pose(scene, config.lean, theta)
        result = hold_pose(scene, q, stance, settings=settings, evaluate_online=False)
        com = scene.center_of_mass(q)
        trials.append(
            {"theta": theta, "held": result.held, "reason": result.reason, "com_x": float(com[0])}
        )
        progress(len(trials), expected, f"tilt: PyBullet trial at {theta:.3f} rad")
        return result.held

    physics = bisect(held, low, high, config.tolerance)
    predictions = {method: predicted_limit(scene, config, method) for method in METHODS}
    # A false positive: an estimator calls a pose stable that fell in PyBullet.
    false_positives = {}
    for method in METHODS:
        _, fails_above = predictions[method]
        fell = [t["theta"] for t in trials if not t["held"]]
        false_positives[method] = sum(
            1 for theta in fell if fails_above is None or theta < fails_above
        )
    limits_com = {}
    for method, bracket in predictions.items():
        limit = _limit(bracket)
        limits_com[method] = (
            None
            if limit is None
            else float(scene.center_of_mass(tilt_pose(scene, config.lean, limit))[0])
        )
    fall = _limit(physics)
    data = {
        "com_x_at_limit": limits_com,
        "com_x_at_fall": None
        if fall is None
        else float(scene.center_of_mass(tilt_pose(scene, config.lean, fall))[0]),
        "toe_x": float(
            max(c.position[0] for c in scene.contacts(tilt_pose(scene, config.lean, 0.0), stance))
        ),
        "config": {
            "lean": config.lean,
            "shoulder_range": list(config.shoulder_range),
            "tolerance": config.tolerance,
            "hold_time": config.hold_time,
        },
        "settings": settings.to_dict(),
        "friction": scene.config.friction.ground,
        "physics_bracket": list(physics),
        "predictions": {m: list(b) for m, b in predictions.items()},
        "false_positives": false_positives,
        "trials": trials,
    }
    return Report("tilt", _markdown(data), data, {"tilt.png": _figure(scene, config, data)})


def _limit(bracket) -> float | None:
    """Midpoint of a bracket, or None when it is open (see :func:`_limit_text`)."""
    low, high = bracket
    if low is None or high is None:
        return None
    return 0.5 * (low + high)


def _markdown(data: dict) -> str:
    fall = _limit(data["physics_bracket"])
    rows = []
    for method, bracket in data["predictions"].items():
        limit = _limit(bracket)
        gap = "" if limit is None or fall is None else f"{100 * (fall - limit) / fall:+.1f} %"
        com = data["com_x_at_limit"][method]
        rows.append(
            [
                method,
                _limit_text(bracket),
                gap,
                "" if com is None else f"{com * 1e3:.1f}",
                data["false_positives"][method],
            ]
        )
    if fall is not None:
        rows.append(["PyBullet fall", f"{fall:.4f}", "", f"{data['com_x_at_fall'] * 1e3:.1f}", ""])
    low, high = data["physics_bracket"]
    if low is None:
        fell = f"fell already at {high:.4f} rad"
    elif high is None:
        fell = f"held over the whole range, up to {low:.4f} rad"
    else:
        fell = f"held at {low:.4f} rad, fell at {high:.4f} rad"
    settings = data["settings"]
    return "\n".join(
        [
            "# Forward tilt on flat ground (paper section IV)",
            "",
            f"Legs lean {math.degrees(data['config']['lean']):.1f} deg at hips and ankles; both "
            f"arms pitch forward by theta. PyBullet: {fell}. The paper's robot fell above "
            "0.560 rad and its CWS predicted 0.546 rad (2.5 % early), with no false positive.",
            "",
            markdown_table(
                [
                    "method",
                    "predicted limit [rad]",
                    "margin before the fall",
                    "CoM x at the limit [mm]",
                    "false positives",
                ],
                rows,
            ),
            "",
            f"The toe edge of the feet is at x = {data['toe_x'] * 1e3:.1f} mm.",
            "",
            f"Physics: time step {settings['time_step'] * 1e3:g} ms, "
            f"{settings['solver_iterations']} solver iterations, ground friction "
            f"{data['friction']}, {settings['hold_time']:g} s hold after "
            f"{settings['pin_time']:g} s pinned; a pose held when its base stayed within "
            f"{settings['drift_limit'] * 100:g} cm. "
            f"Bisection to {data['config']['tolerance']} rad.",
            "",
            "A positive margin means the estimator predicts the fall before it happens "
            "(conservative); a false positive is a trial pose that fell though the estimator "
            "called it stable.",
            "",
            "![tilt](tilt.png)",
            "",
        ]
    )


def _figure(scene: Scene, config: TiltConfig, data: dict):
    thetas = np.linspace(*config.shoulder_range, 60)
    com_x = [scene.center_of_mass(tilt_pose(scene, config.lean, t))[0] for t in thetas]
    figure, axis = plt.subplots(figsize=(7, 4))
    axis.plot(thetas, com_x, color="0.4", label="CoM x [m]")
    for trial in data["trials"]:
        axis.scatter(
            trial["theta"],
            trial["com_x"],
            marker="o" if trial["held"] else "x",
            color="tab:green" if trial["held"] else "tab:red",
        )
    colors = dict(
        zip(METHODS, ("tab:blue", "tab:purple", "tab:orange", "tab:gray", "tab:brown"), strict=True)
    )
    for method, bracket in data["predictions"].items():
        limit = _limit(bracket)
        if limit is not None:
            axis.axvline(limit, color=colors[method], linestyle="--", label=f"{method} limit")
    fall = _limit(data["physics_bracket"])
    if fall is not None:
        axis.axvline(fall, color="tab:red", linewidth=2, label="PyBullet fall")
    axis.axhline(data["toe_x"], color="0.6", linestyle=":", label="toe edge")
    axis.set_xlabel("arm pitch theta [rad]")
    axis.set_ylabel("CoM x [m]")
    axis.set_title("Forward tilt: trials (o held, x fell) and predicted limits")
    axis.legend(fontsize=8)
    return figure


def _limit_text(bracket) -> str:
    """A predicted limit: its value, or which way the bracket is open."""
    low, high = bracket
    if low is None:
        return f"falls already at {high:.4f}"
    if high is None:
        return "never (stable over the range)"
    return f"{0.5 * (low + high):.4f}"
