"""The paper's forward-tilt experiment (section IV, Fig 5, Table II), reproduced in PyBullet.

The robot stands on flat ground leaning forward at hips and ankles (Table II's 9.1 deg; other
leans only as labelled sensitivity rows), and pitches both arms forward by ``theta``, which
moves its CoM towards the toes. Bisection in PyBullet finds the arm angle at which it falls;
bisection on each estimator's verdict (``lp``, ``hull``,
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
from sim.physics import Simulation
from sim.pool import run_tasks
from sim.poses import tilt_pose
from sim.report import Progress, Report, markdown_table, no_progress, physics_section
from sim.search import bisect
from sim.settings import SimSettings
from stability import evaluate

logger = logging.getLogger(__name__)

METHODS = ("lp", "minkowski", "hull", "cone", "zmp")
FEET = "left_foot=ground,right_foot=ground"


@dataclass(frozen=True)
class TiltConfig:
    """Every constant of the tilt experiment.

    Attributes:
        lean: Forward lean of the legs, the reproduction's [rad]: Table II's 9.1 deg (hip
            pitch -9.1, ankle pitch 9.1 deg on DRC Hubo; this humanoid's hip sign is the
            opposite, see ``sim.poses.tilt_pose``).
        sensitivity_leans: Other leans run as labelled sensitivity rows [rad]: 11.5 deg, the
            lean an earlier version used to put the limit near the paper's 0.56 rad.
        shoulder_range: Arm pitch interval searched [rad] (arms down to horizontal).
        tolerance: PyBullet bisection stops when the bracket is this narrow [rad].
        prediction_tolerance: Estimator bisection bracket [rad] (estimators are cheap).
        hold_time: Time each PyBullet trial holds the pose [s] (a tipping robot passes the
            drift limit well within it).
    """

    lean: float = math.radians(9.1)
    sensitivity_leans: tuple[float, ...] = (math.radians(11.5),)
    shoulder_range: tuple[float, float] = (0.0, math.pi / 2)
    tolerance: float = 0.005
    prediction_tolerance: float = 1e-4
    hold_time: float = 3.0

    @classmethod
    def quick(cls) -> TiltConfig:
        return cls(sensitivity_leans=(), tolerance=0.04, hold_time=1.5)

    def describe(self) -> list[tuple[str, str, str]]:
        """(name, value, reason) rows for the report."""
        others = ", ".join(f"{math.degrees(v):.1f} deg" for v in self.sensitivity_leans)
        return [
            ("lean", f"{math.degrees(self.lean):.1f} deg", "Table II: hip -9.1, ankle 9.1 deg"),
            ("sensitivity_leans", others or "none", "other leans, labelled sensitivity rows"),
            (
                "shoulder_range",
                f"{self.shoulder_range[0]:g}-{self.shoulder_range[1]:.4f} rad",
                "arms from hanging to horizontal",
            ),
            ("tolerance", f"{self.tolerance:g} rad", "PyBullet bisection bracket"),
            ("prediction_tolerance", f"{self.prediction_tolerance:g} rad", "estimator bracket"),
        ]


def predicted_limit(scene: Scene, config: TiltConfig, method: str, lean: float | None = None):
    """Bracket of the arm angle [rad] above which ``method`` predicts a fall, at ``lean``
    (default the config's) [rad]."""
    stance = scene.parse_stance(FEET)
    lean = config.lean if lean is None else lean

    def stable(theta: float) -> bool:
        q = tilt_pose(scene, lean, theta)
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
    return bisect(stable, low, high, config.prediction_tolerance)


def study_lean(scene_config, config: TiltConfig, lean: float, settings: SimSettings) -> dict:
    """PyBullet's fall and every estimator's predicted limit at one lean (a pool task)."""
    scene = Scene(scene_config)
    stance = scene.parse_stance(FEET)
    trials: list[dict] = []

    def held(theta: float) -> bool:
        q = tilt_pose(scene, lean, theta)
        result = hold_pose(scene, q, stance, settings=settings, evaluate_online=False)
        com = scene.center_of_mass(q)
        trials.append(
            {"theta": theta, "held": result.held, "reason": result.reason, "com_x": float(com[0])}
        )
        logger.info("tilt lean %.4f: theta %.4f %s", lean, theta, result.reason)
        return result.held

    low, high = config.shoulder_range
    physics = bisect(held, low, high, config.tolerance)
    predictions = {method: predicted_limit(scene, config, method, lean) for method in METHODS}
    # A false positive: an estimator calls a pose stable that fell in PyBullet.
    false_positives = {}
    fell = [t["theta"] for t in trials if not t["held"]]
    for method in METHODS:
        _, fails_above = predictions[method]
        false_positives[method] = sum(
            1 for theta in fell if fails_above is None or theta < fails_above
        )
    limits_com = {}
    for method, bracket in predictions.items():
        limit = _limit(bracket)
        limits_com[method] = (
            None if limit is None else float(scene.center_of_mass(tilt_pose(scene, lean, limit))[0])
        )
    fall = _limit(physics)
    return {
        "lean": lean,
        "com_x_at_limit": limits_com,
        "com_x_at_fall": None
        if fall is None
        else float(scene.center_of_mass(tilt_pose(scene, lean, fall))[0]),
        "toe_x": float(
            max(c.position[0] for c in scene.contacts(tilt_pose(scene, lean, 0.0), stance))
        ),
        "physics_bracket": list(physics),
        "predictions": {m: list(b) for m, b in predictions.items()},
        "false_positives": false_positives,
        "trials": trials,
    }


def run_tilt(
    scene: Scene,
    *,
    quick: bool = False,
    progress: Progress = no_progress,
    workers: int | None = None,
    config: TiltConfig | None = None,
) -> Report:
    """Run the experiment on a flat-ground scene and return its report (one pool task per
    lean: the reproduction's, then the sensitivity rows)."""
    if config is None:
        config = TiltConfig.quick() if quick else TiltConfig()
    settings = SimSettings(hold_time=config.hold_time)
    leans = (config.lean, *config.sensitivity_leans)
    studies = run_tasks(
        study_lean,
        [(scene.config, config, lean, settings) for lean in leans],
        workers=workers,
        progress=progress,
        label="tilt: PyBullet bisection per lean",
    )
    for study, role in zip(studies, ["reproduction"] + ["sensitivity"] * (len(leans) - 1),
                           strict=True):
        study["role"] = role
    with Simulation(scene, scene.standing_configuration(), settings=settings) as simulation:
        friction = simulation.friction
    data = {
        "config": {
            "lean": config.lean,
            "sensitivity_leans": list(config.sensitivity_leans),
            "shoulder_range": list(config.shoulder_range),
            "tolerance": config.tolerance,
            "prediction_tolerance": config.prediction_tolerance,
            "hold_time": config.hold_time,
        },
        "settings": settings.to_dict(),
        "friction": friction,
        "studies": studies,
    }
    markdown = _markdown(data, physics_section(settings, friction, config.describe()))
    return Report("tilt", markdown, data, {"tilt.png": _figure(scene, config, data)})


def _limit(bracket) -> float | None:
    """Midpoint of a bracket, or None when it is open (see :func:`_limit_text`)."""
    low, high = bracket
    if low is None or high is None:
        return None
    return 0.5 * (low + high)


def _fell_text(bracket) -> str:
    low, high = bracket
    if low is None:
        return f"fell already at {high:.4f} rad"
    if high is None:
        return f"held over the whole range, up to {low:.4f} rad"
    return f"held at {low:.4f} rad, fell at {high:.4f} rad"


def _markdown(data: dict, settings_section: str) -> str:
    rows = []
    prose = []
    for study in data["studies"]:
        fall = _limit(study["physics_bracket"])
        lean = f"{math.degrees(study['lean']):.1f} deg ({study['role']})"
        for method, bracket in study["predictions"].items():
            limit = _limit(bracket)
            gap = "" if limit is None or fall is None else f"{100 * (fall - limit) / fall:+.1f} %"
            com = study["com_x_at_limit"][method]
            rows.append(
                [
                    lean,
                    method,
                    _limit_text(bracket),
                    gap,
                    "" if com is None else f"{com * 1e3:.1f}",
                    study["false_positives"][method],
                ]
            )
        fall_com = study["com_x_at_fall"]
        rows.append(
            [
                lean,
                "PyBullet fall",
                "-" if fall is None else f"{fall:.4f}",
                "",
                "" if fall_com is None else f"{fall_com * 1e3:.1f}",
                "",
            ]
        )
        prose.append(_study_sentence(study, lean))
    return "\n".join(
        [
            "# Forward tilt on flat ground (paper section IV)",
            "",
            "The legs lean forward at hips and ankles; both arms pitch forward by theta. The "
            "paper's robot (legs at 9.1 deg) fell above 0.560 rad and its CWS predicted "
            "0.546 rad (2.5 % early), with no false positive.",
            "",
            *prose,
            "",
            markdown_table(
                [
                    "lean",
                    "method",
                    "predicted limit [rad]",
                    "margin before the fall",
                    "CoM x at the limit [mm]",
                    "false positives",
                ],
                rows,
            ),
            "",
            "A positive margin means the estimator predicts the fall before it happens "
            "(conservative); a false positive is a trial pose that fell though the estimator "
            "called it stable.",
            "",
            settings_section,
            "![tilt](tilt.png)",
            "",
        ]
    )


def _study_sentence(study: dict, lean: str) -> str:
    """One sentence per lean, from its numbers."""
    fall = _limit(study["physics_bracket"])
    limits = {m: _limit(b) for m, b in study["predictions"].items()}
    known = [v for v in limits.values() if v is not None]
    text = f"- Lean {lean}: PyBullet {_fell_text(study['physics_bracket'])}"
    if known:
        spread = max(known) - min(known)
        text += (
            f"; the estimators' limits span {min(known):.4f}-{max(known):.4f} rad "
            f"(spread {spread:.1e} rad)"
        )
        if fall is not None:
            gaps = [100 * (fall - v) / fall for v in known]
            side = "before" if min(gaps) > 0 else ("after" if max(gaps) < 0 else "around")
            low, high = min(abs(g) for g in gaps), max(abs(g) for g in gaps)
            size = f"{low:.1f} %" if f"{low:.1f}" == f"{high:.1f}" else f"{low:.1f}-{high:.1f} %"
            text += f", {size} {side} the fall"
    if study["com_x_at_fall"] is not None:
        inside = (study["toe_x"] - study["com_x_at_fall"]) * 1e3
        text += (
            f"; at PyBullet's fall the nominal CoM is {inside:.1f} mm "
            f"{'inside' if inside >= 0 else 'past'} the toe edge"
        )
    fallen = sum(1 for t in study["trials"] if not t["held"])
    counts = study["false_positives"]
    if len(set(counts.values())) == 1:
        text += (
            f"; each estimator called {next(iter(counts.values()))} of the {fallen} fallen "
            "trial poses stable (false positives)."
        )
    else:
        listed = ", ".join(f"{m} {n}" for m, n in counts.items())
        text += f"; false positives among the {fallen} fallen trial poses: {listed}."
    return text


def _figure(scene: Scene, config: TiltConfig, data: dict):
    figure, axes = plt.subplots(
        1, len(data["studies"]), figsize=(7 * len(data["studies"]), 4), squeeze=False
    )
    colors = dict(
        zip(METHODS, ("tab:blue", "tab:purple", "tab:orange", "tab:gray", "tab:brown"), strict=True)
    )
    for axis, study in zip(axes[0], data["studies"], strict=True):
        thetas = np.linspace(*config.shoulder_range, 60)
        com_x = [scene.center_of_mass(tilt_pose(scene, study["lean"], t))[0] for t in thetas]
        axis.plot(thetas, com_x, color="0.4", label="CoM x [m]")
        for trial in study["trials"]:
            axis.scatter(
                trial["theta"],
                trial["com_x"],
                marker="o" if trial["held"] else "x",
                color="tab:green" if trial["held"] else "tab:red",
            )
        for method, bracket in study["predictions"].items():
            limit = _limit(bracket)
            if limit is not None:
                axis.axvline(limit, color=colors[method], linestyle="--", label=f"{method} limit")
        fall = _limit(study["physics_bracket"])
        if fall is not None:
            axis.axvline(fall, color="tab:red", linewidth=2, label="PyBullet fall")
        axis.axhline(study["toe_x"], color="0.6", linestyle=":", label="toe edge")
        axis.set_xlabel("arm pitch theta [rad]")
        axis.set_ylabel("CoM x [m]")
        axis.set_title(
            f"lean {math.degrees(study['lean']):.1f} deg ({study['role']}): o held, x fell"
        )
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
