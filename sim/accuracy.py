"""How often each estimator is right, judged by PyBullet (the paper's proposed follow-up).

Seeded random poses: flat-ground forward tilts (random lean and arm angle) and ladder stances
from the stance IK (three- and four-point, several candidates, hence several CoMs) held with a
random grip strength (finger torque scaled by 0.1-1.5) under a random share (0-1.3) of the
table4 experiment's pelvis load. Each estimator predicts from the scene's contacts with the
same scaled limits and load; PyBullet decides held or fell.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np

from scenes import GRAVITY, Scene
from sim.errors import SimError
from sim.hold import external_wrench, hold_pose
from sim.limits import scale_limits
from sim.poses import tilt_pose
from sim.predict import ratio_json, strength_ratio
from sim.report import Progress, Report, markdown_table, no_progress
from sim.settings import SimSettings
from sim.table4 import LOAD

logger = logging.getLogger(__name__)

METHODS = ("lp", "minkowski", "hull", "cone")
LADDER_STANCES = (
    "left_hand=6,right_hand=6,left_foot=2,right_foot=2",
    "left_hand=7,right_hand=6,left_foot=2,right_foot=2",
    "left_hand=6,right_hand=6,left_foot=2",
    "left_hand=6,left_foot=2,right_foot=2",
)


@dataclass(frozen=True)
class AccuracyConfig:
    """Sizes of the accuracy study.

    Attributes:
        flat_poses: Random flat-ground tilt poses.
        ladder_poses: Random (ladder pose, grip strength) pairs.
        candidates: IK candidates per ladder stance.
        hold_time: PyBullet hold per trial [s].
        seed: Seed of every random draw.
    """

    flat_poses: int = 24
    ladder_poses: int = 32
    candidates: int = 3
    hold_time: float = 2.0
    seed: int = 0

    @classmethod
    def quick(cls) -> AccuracyConfig:
        return cls(flat_poses=3, ladder_poses=3, candidates=1, hold_time=1.0)


@dataclass(frozen=True, eq=False)
class Trial:
    """One pose: where it came from, what PyBullet did, what each estimator said."""

    kind: str
    stance: str
    grip: float
    held: bool
    reason: str
    ratios: dict

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "stance": self.stance,
            "grip": self.grip,
            "held": self.held,
            "reason": self.reason,
            "strength_ratio": {m: ratio_json(r) for m, r in self.ratios.items()},
        }


def _predict(scene: Scene, q, stance, grip: float, force=None) -> dict[str, float]:
    wrench = external_wrench(force, q[:3], scene.center_of_mass(q))
    contacts, limits = scale_limits(
        scene.contacts(q, stance), scene.effector_limits(stance), finger=grip
    )
    com = scene.center_of_mass(q)
    return {m: strength_ratio(contacts, limits, com, scene.robot.mass, m, wrench) for m in METHODS}


def ladder_poses(scene: Scene, config: AccuracyConfig, progress: Progress):
    """Accepted IK candidates of :data:`LADDER_STANCES` (configuration, stance) pairs."""
    from ik import StanceSolver

    solver = StanceSolver(scene)
    poses = []
    for index, text in enumerate(LADDER_STANCES):
        stance = scene.parse_stance(text)
        for solution in solver.candidates(stance, config.candidates):
            if solution.success:
                poses.append((solution.q, stance))
        progress(index + 1, len(LADDER_STANCES), f"accuracy: IK for {text}")
    return poses


def run_accuracy(
    flat_scene: Scene, ladder_scene: Scene, *, quick: bool = False, progress: Progress = no_progress
) -> Report:
    config = AccuracyConfig.quick() if quick else AccuracyConfig()
    rng = np.random.default_rng(config.seed)
    settings = SimSettings(hold_time=config.hold_time)
    total = config.flat_poses + config.ladder_poses
    trials: list[Trial] = []
    feet = flat_scene.parse_stance("left_foot=ground,right_foot=ground")
    for _ in range(config.flat_poses):
        lean, arms = rng.uniform(0.1, 0.25), rng.uniform(0.0, math.pi / 2)
        q = tilt_pose(flat_scene, lean, arms)
        result = hold_pose(flat_scene, q, feet, settings=settings, evaluate_online=False)
        trials.append(
            Trial(
                "flat",
                f"lean {lean:.3f} rad, arms {arms:.3f} rad",
                1.0,
                result.held,
                result.reason,
                _predict(flat_scene, q, feet, 1.0),
            )
        )
        progress(len(trials), total, "accuracy: flat-ground trials")
    poses = ladder_poses(ladder_scene, config, progress) if config.ladder_poses else []
    if config.ladder_poses and not poses:
        raise SimError("the stance IK found no ladder pose for the accuracy study")
    torque = ladder_scene.robot.limbs["left_hand"].finger_torque
    for index in range(config.ladder_poses):
        q, stance = poses[index % len(poses)]
        grip = float(rng.uniform(0.1, 1.5))
        load = float(rng.uniform(0.0, 1.3))
        force = load * np.asarray(LOAD) * ladder_scene.robot.mass * GRAVITY
        result = hold_pose(
            ladder_scene,
            q,
            stance,
            settings=settings,
            finger_torque=grip * torque,
            evaluate_online=False,
            external_force=force,
        )
        trials.append(
            Trial(
                "ladder",
                f"{stance}, load {load:.2f} x table4's",
                grip,
                result.held,
                result.reason,
                _predict(ladder_scene, q, stance, grip, force),
            )
        )
        progress(len(trials), total, "accuracy: ladder trials")
    data = {
        "config": config.__dict__,
        "settings": settings.to_dict(),
        "confusion": confusion(trials),
        "trials": [t.to_dict() for t in trials],
    }
    return Report("accuracy", _markdown(data), data, {"accuracy.png": _figure(trials)})


def confusion(trials: list[Trial]) -> dict:
    """Per method and kind ("all", "flat", "ladder"): true/false positives and negatives,
    where "positive" means predicted stable; refused predictions are counted apart."""
    table = {}
    for method in METHODS:
        table[method] = {}
        for kind in ("all", "flat", "ladder"):
            chosen = [t for t in trials if kind in ("all", t.kind)]
            counts = {"tp": 0, "fp": 0, "tn": 0, "fn": 0, "refused": 0}
            for trial in chosen:
                ratio = trial.ratios[method]
                if math.isnan(ratio):
                    counts["refused"] += 1
                    continue
                stable = ratio <= 1.0
                key = ("t" if stable == trial.held else "f") + ("p" if stable else "n")
                counts[key] += 1
            decided = len(chosen) - counts["refused"]
            counts["accuracy"] = ((counts["tp"] + counts["tn"]) / decided) if decided else None
            table[method][kind] = counts
    return table


def _markdown(data: dict) -> str:
    rows = []
    for method, kinds in data["confusion"].items():
        for kind, c in kinds.items():
            accuracy = "-" if c["accuracy"] is None else f"{100 * c['accuracy']:.0f} %"
            rows.append([method, kind, c["tp"], c["fp"], c["tn"], c["fn"], c["refused"], accuracy])
    held = sum(t["held"] for t in data["trials"])
    return "\n".join(
        [
            "# Estimator accuracy against PyBullet",
            "",
            f"{len(data['trials'])} trials ({held} held). Positive = predicted stable; a false "
            "positive (fp) is a pose the estimator called stable that fell.",
            "",
            markdown_table(
                ["method", "poses", "tp", "fp", "tn", "fn", "refused", "accuracy"], rows
            ),
            "",
            "![accuracy](accuracy.png)",
            "",
        ]
    )


def _figure(trials: list[Trial]):
    figure, axes = plt.subplots(1, len(METHODS), figsize=(4 * len(METHODS), 3.5), sharey=True)
    rng = np.random.default_rng(1)
    for axis, method in zip(axes, METHODS, strict=True):
        for trial in trials:
            ratio = trial.ratios[method]
            if math.isnan(ratio):
                continue
            shown = min(ratio, 10.0) if math.isfinite(ratio) else 10.0
            axis.scatter(
                max(shown, 1e-3),
                int(trial.held) + rng.uniform(-0.08, 0.08),
                marker="o" if trial.kind == "ladder" else "s",
                color="tab:green" if trial.held else "tab:red",
                alpha=0.7,
            )
        axis.axvline(1.0, color="0.3", linestyle="--")
        axis.set_xscale("log")
        axis.set_title(method)
        axis.set_xlabel("strength ratio (inf shown at 10)")
    axes[0].set_yticks([0, 1], ["fell", "held"])
    figure.suptitle(
        "PyBullet outcome against each estimator's strength ratio (o ladder, s flat ground)"
    )
    return figure
