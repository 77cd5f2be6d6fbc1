"""How often each estimator is right, judged by PyBullet (the paper's proposed follow-up).

Seeded random trials from this experiment's own declared distributions (:class:`AccuracyConfig`):
flat-ground forward tilts (random lean and arm angle), and ladder stances from the stance IK
(three- and four-point, on the caged and the open ladder, several IK candidates each) held
with a random grip (finger torque scaled), a random pelvis load and a random friction
coefficient. Each estimator predicts from the scene's contacts with the trial's limits, load
and friction; PyBullet decides held or fell. Every draw is made up front from one seed, and
each trial is an independent pool task, so the results do not depend on the worker count.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np

from scenes import GRAVITY, FrictionConfig, Scene
from sim.errors import SimError, SimInputError
from sim.hold import external_wrench, hold_pose
from sim.limits import nominal_finger_torque, scaled_contacts
from sim.physics import Simulation
from sim.pool import run_tasks
from sim.poses import tilt_pose
from sim.predict import ratio_json, strength_ratio
from sim.report import Progress, Report, markdown_table, no_progress, physics_section
from sim.settings import SimSettings

logger = logging.getLogger(__name__)

METHODS = ("lp", "minkowski", "hull", "cone")
FEET = "left_foot=ground,right_foot=ground"


@dataclass(frozen=True)
class AccuracyConfig:
    """Every constant of the accuracy study (distributions are uniform over each range).

    Attributes:
        flat_trials: Flat-ground tilt trials.
        ladder_trials: Ladder trials (>= 200 in the full run).
        lean_range: Flat ground: forward lean of the legs [rad].
        arms_range: Flat ground: forward pitch of both arms [rad].
        grip_range: Ladder: finger torque as a multiple of the robot file's [-].
        load_backward: Ladder: pelvis force away from the ladder (-x), in m g [-].
        load_lateral: Ladder: pelvis force along the rungs (+-y), in m g [-].
        load_vertical: Ladder: pelvis force up (+z) or down (-z), in m g [-].
        friction_range: Friction coefficient of every contact, rungs and ground alike [-].
        ladder_stances: Three- and four-point stances (limb=rung), each on every ladder.
        ladders: Which ladders: "caged" (the scene as given) and "open" (its cage removed).
        candidates: IK candidates per stance and ladder (several poses, several CoMs).
        hold_time: PyBullet hold per trial [s].
        seed: Seed of every random draw.
    """

    flat_trials: int = 40
    ladder_trials: int = 200
    lean_range: tuple[float, float] = (0.10, 0.25)
    arms_range: tuple[float, float] = (0.0, math.pi / 2)
    grip_range: tuple[float, float] = (0.05, 1.5)
    load_backward: tuple[float, float] = (0.0, 0.5)
    load_lateral: tuple[float, float] = (-0.2, 0.2)
    load_vertical: tuple[float, float] = (-0.3, 0.3)
    friction_range: tuple[float, float] = (0.3, 0.6)
    ladder_stances: tuple[str, ...] = (
        "left_hand=6,right_hand=6,left_foot=2,right_foot=2",
        "left_hand=7,right_hand=6,left_foot=2,right_foot=2",
        "left_hand=9,right_hand=9,left_foot=5,right_foot=5",
        "left_hand=6,right_hand=6,left_foot=2",
        "left_hand=6,left_foot=2,right_foot=2",
        "left_hand=9,right_hand=9,right_foot=5",
    )
    ladders: tuple[str, ...] = ("caged", "open")
    candidates: int = 3
    hold_time: float = 2.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("flat_trials", "ladder_trials", "candidates"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise SimInputError.for_field(f"AccuracyConfig.{name}", value, "an integer >= 0")
        for name in (
            "lean_range",
            "arms_range",
            "grip_range",
            "load_backward",
            "load_lateral",
            "load_vertical",
            "friction_range",
        ):
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise SimInputError.for_field(f"AccuracyConfig.{name}", getattr(self, name),
                                              "(low, high) with low <= high")
        if self.grip_range[0] <= 0 or self.friction_range[0] < 0:
            raise SimInputError.for_field("AccuracyConfig.grip_range, friction_range",
                                          (self.grip_range, self.friction_range),
                                          "grip > 0 and friction >= 0")
        unknown = set(self.ladders) - {"caged", "open"}
        if unknown or not self.ladders:
            raise SimInputError.for_field("AccuracyConfig.ladders", self.ladders,
                                          "'caged' and/or 'open'")

    @classmethod
    def quick(cls) -> AccuracyConfig:
        return cls(flat_trials=3, ladder_trials=4, candidates=1, hold_time=1.0)

    def describe(self) -> list[tuple[str, str, str]]:
        """(name, value, reason) rows for the report."""

        def span(pair, unit=""):
            return f"{pair[0]:g} to {pair[1]:g}{unit}"

        return [
            ("flat_trials", str(self.flat_trials), "flat-ground tilts, both sides of the toe"),
            ("ladder_trials", str(self.ladder_trials), "ladder holds (the issue asks >= 200)"),
            ("lean_range", span(self.lean_range, " rad"), "the tilt experiment's leans and more"),
            ("arms_range", span(self.arms_range, " rad"), "arms hanging to horizontal"),
            ("grip_range", span(self.grip_range, " x"), "finger torque far below to above nominal"),
            ("load_backward", span(self.load_backward, " m g"), "pull away from the ladder"),
            ("load_lateral", span(self.load_lateral, " m g"), "sideways pull along the rungs"),
            ("load_vertical", span(self.load_vertical, " m g"), "a carried load or a lift"),
            ("friction_range", span(self.friction_range), "steel rungs, dry to rubber soles"),
            ("ladder_stances", "; ".join(self.ladder_stances), "3- and 4-point, two heights"),
            ("ladders", ", ".join(self.ladders), "with and without the safety cage"),
            ("candidates", str(self.candidates), "IK candidates per stance: several CoMs"),
            ("hold_time", f"{self.hold_time:g} s", "PyBullet hold after release"),
            ("seed", str(self.seed), "every draw, made up front"),
        ]


def with_friction(scene_config, mu: float):
    """The scene configuration with every friction coefficient set to ``mu``."""
    return dataclasses.replace(scene_config, friction=FrictionConfig(rungs=mu, ground=mu))


def without_cage(scene_config):
    """The scene configuration with its cage removed (the open ladder)."""
    return dataclasses.replace(
        scene_config, cage=dataclasses.replace(scene_config.cage, enabled=False)
    )


def predict(scene: Scene, q, stance, grip: float, force=None) -> dict[str, float]:
    """Every method's strength ratio from the scene's contacts for pose ``q``, with finger
    limits scaled by ``grip`` and a pelvis force [N] (None: gravity only)."""
    com = scene.center_of_mass(q)
    wrench = external_wrench(force, q[:3], com)
    contacts, limits = scaled_contacts(scene.force_limits, scene.contacts(q, stance), finger=grip)
    return {m: strength_ratio(contacts, limits, com, scene.robot.mass, m, wrench) for m in METHODS}


def run_trial(scene_config, q, stance_text: str, grip: float, force, settings) -> dict:
    """One trial (a pool task): PyBullet's outcome and every estimator's ratio."""
    scene = Scene(scene_config)
    stance = scene.parse_stance(stance_text)
    torque = grip * nominal_finger_torque(scene.force_limits)
    force = None if force is None else np.asarray(force, dtype=float)
    result = hold_pose(
        scene,
        np.asarray(q),
        stance,
        settings=settings,
        finger_torque=torque,
        evaluate_online=True,
        external_force=force,
    )
    return {
        "held": result.held,
        "reason": result.reason,
        "lost_holds": result.lost_holds,
        "slipped": result.slipped,
        "final_drift": result.final_drift,
        "max_friction_ratio": result.max_friction_ratio,
        "engine_friction": result.friction,
        "torque_usage": result.torque_usage,
        "released_ratio": result.released_ratio,
        "ratios": predict(scene, np.asarray(q), stance, grip, force),
    }


def ladder_poses(scene: Scene, config: AccuracyConfig, progress: Progress) -> list[dict]:
    """Accepted IK candidates of every stance on every ladder: {"ladder", "stance", "q"}."""
    from ik import StanceSolver

    scenes = {
        "caged": scene,
        "open": Scene(without_cage(scene.config)),
    }
    poses = []
    jobs = [(ladder, text) for ladder in config.ladders for text in config.ladder_stances]
    for index, (ladder, text) in enumerate(jobs):
        target = scenes[ladder]
        stance = target.parse_stance(text)
        for number, solution in enumerate(
            StanceSolver(target).candidates(stance, config.candidates)
        ):
            if solution.success:
                poses.append(
                    {
                        "ladder": ladder,
                        "stance": text,
                        "candidate": number,
                        "q": np.asarray(solution.q),
                    }
                )
            else:
                logger.info(
                    "accuracy: %s %s candidate %d refused: %s",
                    ladder,
                    text,
                    number,
                    solution.reason,
                )
        progress(index + 1, len(jobs), f"accuracy: IK for {ladder} {text}")
    return poses


def draw_trials(scene: Scene, config: AccuracyConfig, poses: list[dict]) -> list[dict]:
    """Every trial's parameters, drawn from one seeded generator in a fixed order."""
    rng = np.random.default_rng(config.seed)
    weight = scene.robot.mass * GRAVITY
    trials = []
    for _ in range(config.flat_trials):
        trials.append(
            {
                "kind": "flat",
                "lean": float(rng.uniform(*config.lean_range)),
                "arms": float(rng.uniform(*config.arms_range)),
                "mu": float(rng.uniform(*config.friction_range)),
                "grip": 1.0,
                "load": None,
            }
        )
    for _ in range(config.ladder_trials):
        pose = poses[int(rng.integers(len(poses)))]
        load = [
            -float(rng.uniform(*config.load_backward)),
            float(rng.uniform(*config.load_lateral)),
            float(rng.uniform(*config.load_vertical)),
        ]
        trials.append(
            {
                "kind": "ladder",
                "ladder": pose["ladder"],
                "stance": pose["stance"],
                "candidate": pose["candidate"],
                "q": pose["q"],
                "grip": float(rng.uniform(*config.grip_range)),
                "mu": float(rng.uniform(*config.friction_range)),
                "load": load,
                "force": (np.asarray(load) * weight).tolist(),
            }
        )
    return trials


def run_accuracy(
    ladder_scene: Scene,
    flat_scene: Scene | None = None,
    *,
    quick: bool = False,
    progress: Progress = no_progress,
    workers: int | None = None,
    config: AccuracyConfig | None = None,
) -> Report:
    """Run the study: ``ladder_scene`` is the caged ladder ("open" is it without its cage);
    ``flat_scene`` defaults to the ``flat_ground`` preset."""
    if config is None:
        config = AccuracyConfig.quick() if quick else AccuracyConfig()
    flat_scene = Scene.load("flat_ground") if flat_scene is None else flat_scene
    if "caged" in config.ladders and not ladder_scene.config.cage.enabled:
        raise SimInputError(
            f"accuracy: scene {ladder_scene.name!r} has no cage; run it with ladders=('open',)"
        )
    settings = SimSettings(hold_time=config.hold_time)
    poses = ladder_poses(ladder_scene, config, progress) if config.ladder_trials else []
    if config.ladder_trials and not poses:
        raise SimError("the stance IK found no ladder pose for the accuracy study")
    drawn = draw_trials(ladder_scene, config, poses)
    bases = {"caged": ladder_scene.config, "open": without_cage(ladder_scene.config)}
    tasks = []
    for trial in drawn:
        if trial["kind"] == "flat":
            q = tilt_pose(flat_scene, trial["lean"], trial["arms"])
            tasks.append(
                (with_friction(flat_scene.config, trial["mu"]), q, FEET, 1.0, None, settings)
            )
        else:
            base = bases[trial["ladder"]]
            tasks.append(
                (
                    with_friction(base, trial["mu"]),
                    trial["q"],
                    trial["stance"],
                    trial["grip"],
                    trial["force"],
                    settings,
                )
            )
    outcomes = run_tasks(
        run_trial, tasks, workers=workers, progress=progress, label="accuracy: PyBullet trials"
    )
    trials = []
    for index, (trial, outcome) in enumerate(zip(drawn, outcomes, strict=True)):
        record = {k: v for k, v in trial.items() if k not in ("q", "force")}
        record["index"] = index
        record.update(outcome)
        trials.append(record)
    with Simulation(
        ladder_scene, ladder_scene.standing_configuration(), settings=settings
    ) as simulation:
        friction = simulation.friction
    data = {
        "config": dataclasses.asdict(config),
        "settings": settings.to_dict(),
        "scene_friction": friction,
        "confusion": confusion(trials),
        "wrong": wrong_verdicts(trials),
        "trials": [_json_trial(t) for t in trials],
    }
    section = physics_section(
        settings,
        friction,
        [
            (
                "trial friction",
                f"{config.friction_range[0]:g}-{config.friction_range[1]:g}",
                "each trial sets rungs and ground to its draw (the rows above: the scene's own)",
            )
        ]
        + config.describe(),
    )
    return Report("accuracy", _markdown(data, section), data, {"accuracy.png": _figure(trials)})


def _json_trial(trial: dict) -> dict:
    out = dict(trial)
    out["ratios"] = {m: ratio_json(r) for m, r in trial["ratios"].items()}
    out["released_ratio"] = ratio_json(trial["released_ratio"])
    return out


def verdict(ratio: float) -> str | None:
    """ "stable" (ratio <= 1), "unstable", or None when the method refused (NaN)."""
    if math.isnan(ratio):
        return None
    return "stable" if ratio <= 1.0 else "unstable"


def confusion(trials: list[dict]) -> dict:
    """Per method and kind ("all", "flat", "ladder", "caged", "open"): the counts of
    predicted stable and held (tp), stable and fell (fp), unstable and fell (tn), unstable
    and held (fn); refused predictions counted apart; accuracy over the decided ones."""
    table = {}
    for method in METHODS:
        table[method] = {}
        for kind in ("all", "flat", "ladder", "caged", "open"):
            chosen = [t for t in trials if kind in ("all", t["kind"]) or kind == t.get("ladder")]
            counts = {"trials": len(chosen), "tp": 0, "fp": 0, "tn": 0, "fn": 0, "refused": 0}
            for trial in chosen:
                said = verdict(trial["ratios"][method])
                if said is None:
                    counts["refused"] += 1
                elif said == "stable":
                    counts["tp" if trial["held"] else "fp"] += 1
                else:
                    counts["fn" if trial["held"] else "tn"] += 1
            decided = counts["tp"] + counts["fp"] + counts["tn"] + counts["fn"]
            counts["accuracy"] = (counts["tp"] + counts["tn"]) / decided if decided else None
            table[method][kind] = counts
    return table


def wrong_verdicts(trials: list[dict]) -> dict:
    """Per method, every wrong verdict: the trial, its ratio and its margin ``ratio - 1``
    (negative: called stable but fell; positive: called unstable but held)."""
    wrong = {}
    for method in METHODS:
        wrong[method] = []
        for trial in trials:
            ratio = trial["ratios"][method]
            said = verdict(ratio)
            if said is None or (said == "stable") == trial["held"]:
                continue
            wrong[method].append(
                {
                    "index": trial["index"],
                    "kind": trial["kind"],
                    "ladder": trial.get("ladder"),
                    "stance": trial.get("stance"),
                    "held": trial["held"],
                    "ratio": ratio_json(ratio),
                    "margin": ratio_json(ratio - 1.0),
                    "grip": trial["grip"],
                    "mu": trial["mu"],
                    "load": trial["load"],
                    "reason": trial["reason"],
                    "released_ratio": ratio_json(trial["released_ratio"]),
                    "saturated": [j for j, u in trial["torque_usage"].items() if u >= 0.99],
                    "max_friction_ratio": trial["max_friction_ratio"],
                }
            )
    return wrong


def _percent(value) -> str:
    return "-" if value is None else f"{100 * value:.1f} %"


def _markdown(data: dict, settings_section: str) -> str:
    trials = data["trials"]
    rows = []
    for method, kinds in data["confusion"].items():
        for kind, c in kinds.items():
            if c["trials"] == 0:
                continue
            rows.append(
                [
                    method,
                    kind,
                    c["trials"],
                    c["tp"],
                    c["fp"],
                    c["tn"],
                    c["fn"],
                    c["refused"],
                    _percent(c["accuracy"]),
                ]
            )
    held = sum(t["held"] for t in trials)
    flat = sum(t["kind"] == "flat" for t in trials)
    slipped = sum(1 for t in trials if t["reason"].startswith("slipped"))
    friction_seen = [t["max_friction_ratio"] for t in trials if t["max_friction_ratio"]]
    over = [
        t for t in trials if t["max_friction_ratio"] and t["max_friction_ratio"] > t["mu"] + 1e-3
    ]
    wrong_lines = []
    for method, items in data["wrong"].items():
        if not items:
            wrong_lines += [f"`{method}`: no wrong verdict.", ""]
            continue
        wrong_lines += [
            f"`{method}`: {len(items)} wrong verdict(s).",
            "",
            markdown_table(
                [
                    "#",
                    "trial",
                    "grip",
                    "mu",
                    "load [m g]",
                    "outcome",
                    "ratio",
                    "ratio - 1",
                    "lp of engine contacts at release",
                    "saturated servos",
                    "PyBullet",
                ],
                [
                    [
                        w["index"],
                        w["kind"]
                        + ("" if w["ladder"] is None else f" {w['ladder']} {w['stance']}"),
                        f"{w['grip']:.2f}",
                        f"{w['mu']:.2f}",
                        "-" if w["load"] is None else ", ".join(f"{v:+.2f}" for v in w["load"]),
                        "held" if w["held"] else "fell",
                        _ratio_text(w["ratio"]),
                        _ratio_text(w["margin"], signed=True),
                        _ratio_text(w["released_ratio"]),
                        ", ".join(w["saturated"]) or "none",
                        w["reason"],
                    ]
                    for w in items
                ],
            ),
            "",
        ]
    summary = []
    for method, kinds in data["confusion"].items():
        ladder = kinds["ladder"]
        if ladder["trials"] and ladder["accuracy"] is not None:
            summary.append(
                f"`{method}` {_percent(ladder['accuracy'])} ({ladder['fp']} false positives, "
                f"{ladder['fn']} false negatives, {ladder['refused']} refused)"
            )
        elif ladder["trials"]:
            summary.append(f"`{method}` refused all {ladder['refused']} ladder trials")
    return "\n".join(
        [
            "# Estimator accuracy against PyBullet",
            "",
            f"{len(trials)} trials ({flat} flat ground, {len(trials) - flat} ladder); "
            f"{held} held. Positive = predicted stable (strength ratio <= 1); a false "
            "positive (fp) is a pose the estimator called stable that fell in PyBullet. "
            f"{slipped} trial(s) failed only by a pad slipping more than the slip distance.",
            "",
            "On the ladder: " + "; ".join(summary) + ".",
            "",
            (
                "Largest |friction| / normal force of any loaded engine contact point (normal "
                f"force > 1 N): {max(friction_seen):.4f}; {len(over)} trial(s) exceeded their "
                "own mu by more than 1e-3."
                if friction_seen
                else "No loaded engine contact point."
            ),
            "",
            markdown_table(
                ["method", "subset", "trials", "tp", "fp", "tn", "fn", "refused", "accuracy"],
                rows,
            ),
            "",
            "## Wrong verdicts (ratio - 1: negative = called stable, fell)",
            "",
            *wrong_lines,
            "",
            settings_section,
            "![accuracy](accuracy.png)",
            "",
        ]
    )


def _ratio_text(value, signed: bool = False) -> str:
    if value is None:
        return "n/a"
    if value == "inf":
        return "inf"
    return f"{value:+.3f}" if signed else f"{value:.3f}"


def _figure(trials: list[dict]):
    figure, axes = plt.subplots(1, len(METHODS), figsize=(4 * len(METHODS), 3.5), sharey=True)
    rng = np.random.default_rng(1)  # vertical jitter only, so the points do not overlap
    for axis, method in zip(axes, METHODS, strict=True):
        for trial in trials:
            ratio = trial["ratios"][method]
            if math.isnan(ratio):
                continue
            shown = min(ratio, 10.0) if math.isfinite(ratio) else 10.0
            axis.scatter(
                max(shown, 1e-3),
                int(trial["held"]) + rng.uniform(-0.12, 0.12),
                marker="s"
                if trial["kind"] == "flat"
                else ("o" if trial.get("ladder") == "caged" else "^"),
                color="tab:green" if trial["held"] else "tab:red",
                alpha=0.6,
                s=18,
            )
        axis.axvline(1.0, color="0.3", linestyle="--")
        axis.set_xscale("log")
        axis.set_title(method)
        axis.set_xlabel("predicted strength ratio (inf at 10)")
    axes[0].set_yticks([0, 1], ["fell", "held"])
    figure.suptitle(
        "PyBullet outcome against each estimator's ratio (s flat, o caged, ^ open ladder)"
    )
    return figure
