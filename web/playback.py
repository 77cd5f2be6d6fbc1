"""A plan (``rung.plan/1``) as a timeline the viewer steps through: every waypoint in time
order, the moves with their metrics, the plan's configurations in a scene's joint order, and
an optional replay result with the measured strength ratios.

Plain data only: a :class:`planner.Plan` in, frozen summaries out.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner import Plan, PlanStance, Segment, Waypoint
from stability.json_file import read_json
from web.errors import UnreadableReplayFileError, ViewerInputError

#: Largest replay file read [bytes]: a whole climb's, samples included, is about 12 MB.
MAX_REPLAY_BYTES = 2**30


@dataclass(frozen=True)
class TimelineEntry:
    """One waypoint of the plan: its segment, index in that segment, time [s] and move."""

    segment: int
    waypoint: int
    t: float
    move: int


@dataclass(frozen=True)
class MoveSummary:
    """One move of the plan with its metrics over its waypoints.

    Attributes:
        index: Position in the plan's moves.
        limb: The moving limb (None for a move made of shifts only).
        segments: Indices [first, last] of its segments.
        entries: Timeline indices [first, last] of its waypoints.
        worst_ratio: Largest ``lp`` strength ratio of its waypoints [-] (the least margin).
        min_clearance: Smallest clearance of its waypoints [m].
        planning_time: Planning time the plan reports [s] (None when it gives none).
        status: ``planned`` or ``failed`` (the plan's word, ``planned`` when it gives none).
        reason: Why it failed ("" otherwise).
        start: Time of its first waypoint [s].
        end: Time of its last waypoint [s].
    """

    index: int
    limb: str | None
    segments: tuple[int, int]
    entries: tuple[int, int]
    worst_ratio: float
    min_clearance: float
    planning_time: float | None
    status: str
    reason: str
    start: float
    end: float

    @property
    def label(self) -> str:
        limb = self.limb or "shift"
        return f"move {self.index + 1}: {limb} ({self.start:.2f}-{self.end:.2f} s)"


@dataclass(frozen=True)
class ReplaySegment:
    """One replayed segment: the plan's predicted and the physics' measured ``lp`` strength
    ratios [-] (None when not evaluated; ``inf`` when nothing could hold the load).

    Attributes:
        segment: Index of the segment in the plan.
        status: ``completed``, ``failed`` or ``not_run`` (the replay's word).
        predicted: Largest ratio the plan gives its waypoints.
        predicted_at_torque: The same, recomputed at the replay's finger torque.
        measured: Largest ratio of the engine's contacts during the segment.
        measured_median: Median of those.
        reason: The failure, when ``failed`` ("" otherwise).
        friction_need: Least share of its friction the plan's support needs (None in replay
            files without it).
        friction_used: Largest friction use of a supporting limb in the engine (None when
            not measured).
        force_gap_median: Median over the samples of the largest |engine - commanded|
            contact force of a supporting limb [N] (None under position servos, or in replay
            files without it).
        force_gap: Its peak [N], and ``force_gap_limb`` the peak's limb.
    """

    segment: int
    status: str
    predicted: float | None
    predicted_at_torque: float | None
    measured: float | None
    measured_median: float | None
    reason: str = ""
    friction_need: float | None = None
    friction_used: float | None = None
    force_gap_median: float | None = None
    force_gap: float | None = None
    force_gap_limb: str | None = None


@dataclass(frozen=True)
class Replay:
    """A replay result (``rung replay plan.json --json``) as the viewer lists it.

    Attributes:
        completed: Whether the whole plan completed in physics.
        reason: One sentence: completed, or the first failure.
        finger_torque: Finger joint torque limit of the replay [N m] (None if not given).
        segments: The replayed segments, in plan order.
    """

    completed: bool
    reason: str
    finger_torque: float | None
    segments: tuple[ReplaySegment, ...]


def _group_moves(plan: Plan) -> list[tuple[int, int]]:
    """[first, last] segment indices of each move: the plan's own, or consecutive segments
    leaving the same stance when it lists none."""
    if plan.moves:
        return [move.segments for move in plan.moves if move.segments is not None]
    groups: list[tuple[int, int]] = []
    for index, segment in enumerate(plan.segments):
        if groups and plan.segments[groups[-1][0]].stance == segment.stance:
            groups[-1] = (groups[-1][0], index)
        else:
            groups.append((index, index))
    return groups


class Timeline:
    """Every waypoint of ``plan`` in time order, and its moves.

    Raises:
        ViewerInputError: when the plan has no waypoint to show or its moves name segments it
            does not have.
    """

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        if not plan.segments:
            raise ViewerInputError("segments", [], "a plan with at least one segment to show")
        groups = _group_moves(plan)
        move_of_segment = {}
        for move, (first, last) in enumerate(groups):
            if last >= len(plan.segments):
                raise ViewerInputError(f"moves[{move}].segments", [first, last],
                                    f"segment indices below {len(plan.segments)}")
            for index in range(first, last + 1):
                move_of_segment.setdefault(index, move)
        entries = []
        for segment_index, segment in enumerate(plan.segments):
            move = move_of_segment.get(segment_index, -1)
            for k, waypoint in enumerate(segment.waypoints):
                entries.append(TimelineEntry(segment_index, k, waypoint.t, move))
        self.entries: tuple[TimelineEntry, ...] = tuple(entries)
        self._times = [entry.t for entry in entries]
        moves = []
        for move, (first, last) in enumerate(groups):
            members = [i for i, e in enumerate(entries) if first <= e.segment <= last]
            waypoints = [self.waypoint(i) for i in members]
            own = plan.moves[move] if plan.moves else None
            limbs = {plan.segments[s].moving_limb for s in range(first, last + 1)} - {None}
            moves.append(MoveSummary(
                index=move,
                limb=own.limb if own else (sorted(limbs)[0] if limbs else None),
                segments=(first, last),
                entries=(members[0], members[-1]),
                worst_ratio=max(w.strength_ratio for w in waypoints),
                min_clearance=min(w.clearance for w in waypoints),
                planning_time=own.planning_time if own else None,
                status=own.status if own else "planned",
                reason=own.reason if own else "",
                start=waypoints[0].t,
                end=waypoints[-1].t,
            ))
        self.moves: tuple[MoveSummary, ...] = tuple(moves)

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def duration(self) -> float:
        """Time of the last waypoint [s]."""
        return self._times[-1]

    def segment(self, index: int) -> Segment:
        return self.plan.segments[self.entries[index].segment]

    def waypoint(self, index: int) -> Waypoint:
        entry = self.entries[index]
        return self.plan.segments[entry.segment].waypoints[entry.waypoint]

    def support(self, index: int) -> PlanStance:
        return self.segment(index).support

    def index_at(self, t: float) -> int:
        """The last waypoint at or before time ``t`` [s] (the first one before the start)."""
        return max(0, bisect.bisect_right(self._times, t) - 1)

    def label(self, index: int) -> str:
        entry = self.entries[index]
        segment = self.plan.segments[entry.segment]
        limb = segment.moving_limb or "CoM"
        move = f"move {entry.move + 1}, " if entry.move >= 0 else ""
        return (f"waypoint {index + 1} of {len(self)} (t = {entry.t:.2f} s; {move}"
                f"{segment.kind} of {limb}, segment {entry.segment + 1})")


def configuration_map(plan_joint_names: Sequence[str], scene_joint_names: Sequence[str]):
    """A function mapping a plan's q (its joint order) to the scene's joint order.

    Raises:
        ViewerInputError: naming the joints one side has and the other lacks.
    """
    plan_names, scene_names = list(plan_joint_names), list(scene_joint_names)
    missing = [name for name in scene_names if name not in plan_names]
    extra = [name for name in plan_names if name not in scene_names]
    if missing or extra:
        raise ViewerInputError(
            "joint_names", (missing or extra)[:5],
            f"the scene robot's joints ({len(scene_names)}); the plan lacks {missing[:5]} "
            f"and has unknown {extra[:5]}",
        )
    order = np.array([7 + plan_names.index(name) for name in scene_names], dtype=int)

    def to_scene(q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return np.concatenate([q[:7], q[order]])

    return to_scene


def _ratio(path: str, value) -> float | None:
    if value is None:
        return None
    if value == "inf":
        return math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise ViewerInputError(path, value, 'a strength ratio >= 0, "inf" or null')
    return float(value)


def _force(path: str, value) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
        math.isfinite(value) and value >= 0
    ):
        raise ViewerInputError(path, value, "a force >= 0 [N] or null")
    return float(value)


def load_replay(path: str | Path, segment_count: int) -> Replay:
    """Read the JSON that ``rung replay plan.json --json`` prints.

    Uses its ``completed``, ``reason``, ``finger_torque`` and, per entry of ``segments``,
    ``index``, ``status``, ``predicted_ratio``, ``predicted_ratio_at_torque``,
    ``measured_ratio``, ``measured_ratio_median``, ``friction_need``, ``friction_used``,
    ``force_gap_median``, ``force_gap``, ``force_gap_limb`` and ``failure.reason``; other keys
    (the samples, the settings) are ignored.

    Raises:
        ViewerInputError: the file is unreadable, not JSON, or a used field is malformed or
            names a segment the plan does not have (``segment_count`` segments).
    """
    path = Path(path)
    data = read_json(path, UnreadableReplayFileError, "replay file", max_bytes=MAX_REPLAY_BYTES)
    if not isinstance(data, Mapping):
        raise ViewerInputError(str(path), type(data).__name__,
                               "a JSON object as printed by rung replay --json")
    for key in ("completed", "reason", "segments"):
        if key not in data:
            raise ViewerInputError(f"{path}: {key}", None,
                                   "a field of rung replay --json's output (missing)")
    if not isinstance(data["completed"], bool):
        raise ViewerInputError(f"{path}: completed", data["completed"], "true or false")
    if not isinstance(data["segments"], list):
        raise ViewerInputError(f"{path}: segments", data["segments"],
                               "a list of replayed segments")
    torque = data.get("finger_torque")
    if torque is not None and (isinstance(torque, bool) or not isinstance(torque, (int, float))):
        raise ViewerInputError(f"{path}: finger_torque", torque, "a torque [N m] or null")
    segments = []
    for position, item in enumerate(data["segments"]):
        where = f"{path}: segments[{position}]"
        if not isinstance(item, Mapping):
            raise ViewerInputError(where, item, "an object")
        index = item.get("index")
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < segment_count:
            raise ViewerInputError(f"{where}.index", index,
                                   f"a segment index 0..{segment_count - 1} of the plan")
        failure = item.get("failure")
        reason = ""
        if isinstance(failure, Mapping):
            reason = str(failure.get("reason", ""))
        elif failure is not None:
            raise ViewerInputError(f"{where}.failure", failure, "an object or null")
        gap_limb = item.get("force_gap_limb")
        if gap_limb is not None and not isinstance(gap_limb, str):
            raise ViewerInputError(f"{where}.force_gap_limb", gap_limb, "a limb name or null")
        segments.append(ReplaySegment(
            segment=index,
            status=str(item.get("status", "")),
            predicted=_ratio(f"{where}.predicted_ratio", item.get("predicted_ratio")),
            predicted_at_torque=_ratio(f"{where}.predicted_ratio_at_torque",
                                       item.get("predicted_ratio_at_torque")),
            measured=_ratio(f"{where}.measured_ratio", item.get("measured_ratio")),
            measured_median=_ratio(f"{where}.measured_ratio_median",
                                   item.get("measured_ratio_median")),
            reason=reason,
            friction_need=_ratio(f"{where}.friction_need", item.get("friction_need")),
            friction_used=_ratio(f"{where}.friction_used", item.get("friction_used")),
            force_gap_median=_force(f"{where}.force_gap_median", item.get("force_gap_median")),
            force_gap=_force(f"{where}.force_gap", item.get("force_gap")),
            force_gap_limb=gap_limb,
        ))
    return Replay(completed=data["completed"], reason=str(data["reason"]),
                  finger_torque=None if torque is None else float(torque),
                  segments=tuple(segments))
