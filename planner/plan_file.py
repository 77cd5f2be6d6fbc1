"""The plan file, ``"format": "rung.plan/1"``: a planned climb as plain JSON.

Any tool can re-check a plan without rung: it carries the scene it was planned in, the robot's
mass and joint order, and at every waypoint the configuration, the CoM and the contacts that
support it. Layout (every length in metres, angles in radians, forces in newtons, times in
seconds)::

    {
      "format": "rung.plan/1",
      "scene": {"name": "ladder_caged", "overrides": ["ladder.rung_spacing=0.33"],
                "parameters": {...the resolved scene config, as `rung scene show`...}},
      "mass": 58.2,                                   # [kg]
      "joint_names": ["left_hip_yaw", ...],           # order of q[7:]
      "stances": [                                    # in climb order
        {"holds": {"left_hand": {"rung": 4, "along": 0.0}, "right_hand": ...,
                   "left_foot": {"ground": true}, "right_foot": null}}, ...],
      "segments": [
        {"kind": "lift",                              # shift | lift | swing | place
         "moving_limb": "left_foot",                  # null for a shift
         "stance": 0,                                 # index of the stance the move leaves
         "support": {"holds": {...}},                 # holds kept exact during the segment
         "whitelist": {"holds": {...}},               # holds the moving limb may touch
         "effector_limits": {"left_hand": 285.4, "left_hand_fingers": 117.7, ...},
         "waypoints": [
           {"t": 0.0,                                 # [s] from the plan's start
            "q": [x, y, z, qx, qy, qz, qw, ...joints in joint_names order],
            "com": [x, y, z],
            "strength_ratio": 0.41,                   # lp, <= 1 is stable
            "clearance": 0.012,                       # [m] nearest non-whitelisted pair
            "contacts": [{"position": [...], "normal": [...], "mu": 0.4,
                          "max_force": 570.9, "effector": "left_hand"}, ...]}, ...]}, ...],
      "moves": [{"limb": "left_foot", "from_stance": 0, "to_stance": 1,
                 "segments": [0, 3], "planning_time": 0.41, "status": "planned",
                 "reason": ""}, ...],
      "complete": true,                               # false for a partial plan
      "failure": null                                 # why planning stopped, when partial
    }

``moves`` is optional (other planners may leave it out). :func:`load_plan` checks every field
and names the path of a bad one (``segments[2].waypoints[5].q``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.errors import PlanFileError, UnreadablePlanFileError
from stability.json_file import read_json

FORMAT = "rung.plan/1"
SEGMENT_KINDS = ("shift", "lift", "swing", "place")
LIMB_NAMES = ("left_hand", "right_hand", "left_foot", "right_foot")
MOVE_STATUSES = ("planned", "failed")
#: Largest plan file read [bytes]: a climb of 13 moves writes about 18 MB (1.4 MB a move), so
#: this admits climbs of about 700 moves.
MAX_PLAN_BYTES = 2**30
#: Largest accepted deviation of a base quaternion's norm from 1 [-].
QUATERNION_TOLERANCE = 1e-4


def _fail(path: str, value, expected: str) -> PlanFileError:
    return PlanFileError(path, value, expected)


def _number(path: str, value, *, minimum: float | None = None, allow_inf: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        if allow_inf and value == "inf":
            return math.inf
        raise _fail(path, value, "a number")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not (allow_inf and value > 0)):
        raise _fail(path, value, "a finite number")
    if minimum is not None and value < minimum:
        raise _fail(path, value, f"a number >= {minimum:g}")
    return value


def _vector(path: str, value, length: int | None = None) -> np.ndarray:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise _fail(path, value, f"a list of {length or 'n'} numbers")
    if length is not None and len(value) != length:
        raise _fail(path, value, f"a list of {length} numbers, got {len(value)}")
    array = np.array([_number(f"{path}[{i}]", v) for i, v in enumerate(value)], dtype=float)
    array.setflags(write=False)
    return array


def _mapping(path: str, value) -> Mapping:
    if not isinstance(value, Mapping):
        raise _fail(path, value, "an object")
    return value


def _keys(path: str, value: Mapping, required: Sequence[str], optional: Sequence[str] = ()):
    missing = [key for key in required if key not in value]
    if missing:
        raise _fail(f"{path}.{missing[0]}" if path else missing[0], None,
                    f"a field named {missing[0]!r} (missing)")
    unknown = [key for key in value if key not in required and key not in optional]
    if unknown:
        where = f"{path}.{unknown[0]}" if path else unknown[0]
        raise _fail(where, value[unknown[0]],
                    f"no such field; valid fields: {', '.join(list(required) + list(optional))}")


def _json_number(value: float):
    return value if math.isfinite(value) else "inf"


# -- holds --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlanHold:
    """Where one limb rests: on rung ``rung`` (1 = lowest) shifted ``along`` [m] from its slot,
    or on the ground (``rung`` None)."""

    rung: int | None = None
    along: float = 0.0

    def __post_init__(self) -> None:
        if self.rung is not None and (
            isinstance(self.rung, bool) or not isinstance(self.rung, int) or self.rung < 1
        ):
            raise _fail("rung", self.rung, "an integer >= 1 (1 = lowest rung)")
        if not (isinstance(self.along, (int, float)) and math.isfinite(self.along)):
            raise _fail("along", self.along, "a finite number [m]")
        if self.rung is None and self.along != 0.0:
            raise _fail("along", self.along, "0 for a hold on the ground")

    @property
    def ground(self) -> bool:
        return self.rung is None

    def to_dict(self) -> dict:
        if self.rung is None:
            return {"ground": True}
        return {"rung": self.rung, "along": float(self.along)}

    @classmethod
    def from_dict(cls, data, path: str) -> PlanHold:
        data = _mapping(path, data)
        if "ground" in data:
            _keys(path, data, ("ground",))
            if data["ground"] is not True:
                raise _fail(f"{path}.ground", data["ground"], "true")
            return cls()
        _keys(path, data, ("rung",), ("along",))
        rung = data["rung"]
        if isinstance(rung, bool) or not isinstance(rung, int) or rung < 1:
            raise _fail(f"{path}.rung", rung, "an integer >= 1 (1 = lowest rung)")
        return cls(rung, _number(f"{path}.along", data.get("along", 0.0)))


@dataclass(frozen=True)
class PlanStance:
    """Limb -> hold (None: the limb is free), for the four limbs."""

    holds: Mapping[str, PlanHold | None]

    def __post_init__(self) -> None:
        holds = dict(self.holds)
        for limb in holds:
            if limb not in LIMB_NAMES:
                raise _fail(f"holds.{limb}", holds[limb],
                            f"a limb name; valid limbs: {', '.join(LIMB_NAMES)}")
        for limb in LIMB_NAMES:
            value = holds.setdefault(limb, None)
            if value is not None and not isinstance(value, PlanHold):
                raise _fail(f"holds.{limb}", value, "a PlanHold or None")
        object.__setattr__(self, "holds", {limb: holds[limb] for limb in LIMB_NAMES})

    def items(self) -> list[tuple[str, PlanHold]]:
        """(limb, hold) of the limbs that rest on something."""
        return [(limb, hold) for limb, hold in self.holds.items() if hold is not None]

    def to_dict(self) -> dict:
        return {"holds": {limb: None if h is None else h.to_dict() for limb, h in
                          self.holds.items()}}

    def to_text(self) -> str:
        """The stance in ``rung``'s stance syntax (``left_hand=6,...,right_foot=ground``)."""
        parts = []
        for limb, hold in self.items():
            if hold.ground:
                parts.append(f"{limb}=ground")
            elif hold.along:
                parts.append(f"{limb}={hold.rung}@{hold.along:g}")
            else:
                parts.append(f"{limb}={hold.rung}")
        return ",".join(parts) if parts else "none"

    @classmethod
    def from_dict(cls, data, path: str) -> PlanStance:
        data = _mapping(path, data)
        _keys(path, data, ("holds",))
        holds = _mapping(f"{path}.holds", data["holds"])
        result = {}
        for limb, value in holds.items():
            if limb not in LIMB_NAMES:
                raise _fail(f"{path}.holds.{limb}", value,
                            f"a limb name; valid limbs: {', '.join(LIMB_NAMES)}")
            result[limb] = None if value is None else PlanHold.from_dict(
                value, f"{path}.holds.{limb}")
        return cls(result)


# -- waypoints and segments ---------------------------------------------------------------------


def _contact_from_dict(data, path: str):
    from stability import Contact
    from stability.errors import StabilityInputError

    data = _mapping(path, data)
    _keys(path, data, ("position", "normal", "mu", "max_force", "effector"))
    position = _vector(f"{path}.position", data["position"], 3)
    normal = _vector(f"{path}.normal", data["normal"], 3)
    mu = _number(f"{path}.mu", data["mu"], minimum=0.0)
    max_force = _number(f"{path}.max_force", data["max_force"])
    effector = data["effector"]
    if not isinstance(effector, str) or not effector:
        raise _fail(f"{path}.effector", effector, "a non-empty effector name")
    try:
        return Contact(position, normal, mu, max_force, effector)
    except StabilityInputError as error:
        raise PlanFileError(path, dict(data), "a valid contact", detail=str(error)) from error


@dataclass(frozen=True, eq=False)
class Waypoint:
    """One checked configuration of a plan.

    Attributes:
        t: Time from the plan's start [s].
        q: Configuration, pinocchio layout (base xyz [m], base quaternion x y z w, then the
            plan's ``joint_names`` [rad]), shape (7 + joints,).
        com: Centre of mass in the world, shape (3,) [m].
        strength_ratio: ``lp`` strength ratio of the supporting contacts [-] (<= 1 stable).
        clearance: Signed distance of the nearest non-whitelisted collision pair [m].
        contacts: The ``stability.Contact``s that support this configuration.
    """

    t: float
    q: np.ndarray
    com: np.ndarray
    strength_ratio: float
    clearance: float
    contacts: tuple = ()

    def __post_init__(self) -> None:
        from stability import Contact

        object.__setattr__(self, "t", _number("t", self.t, minimum=0.0))
        q = _vector("q", self.q)
        if len(q) < 7:
            raise _fail("q", q.tolist(), "base xyz, quaternion xyzw and the joints (>= 7)")
        norm = float(np.linalg.norm(q[3:7]))
        if abs(norm - 1.0) > QUATERNION_TOLERANCE:
            raise _fail("q[3:7]", q[3:7].tolist(),
                        f"a unit quaternion x y z w (norm {norm:.6f})")
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "com", _vector("com", self.com, 3))
        object.__setattr__(self, "strength_ratio",
                           _number("strength_ratio", self.strength_ratio, minimum=0.0,
                                   allow_inf=True))
        object.__setattr__(self, "clearance", _number("clearance", self.clearance))
        contacts = tuple(self.contacts)
        for index, contact in enumerate(contacts):
            if not isinstance(contact, Contact):
                raise _fail(f"contacts[{index}]", contact, "a stability.Contact")
        object.__setattr__(self, "contacts", contacts)

    def to_dict(self) -> dict:
        return {
            "t": self.t,
            "q": self.q.tolist(),
            "com": self.com.tolist(),
            "strength_ratio": _json_number(self.strength_ratio),
            "clearance": self.clearance,
            "contacts": [contact.to_dict() for contact in self.contacts],
        }

    @classmethod
    def from_dict(cls, data, path: str, nq: int) -> Waypoint:
        data = _mapping(path, data)
        _keys(path, data, ("t", "q", "com", "strength_ratio", "clearance", "contacts"))
        q = _vector(f"{path}.q", data["q"], nq)
        norm = float(np.linalg.norm(q[3:7]))
        if abs(norm - 1.0) > QUATERNION_TOLERANCE:
            raise _fail(f"{path}.q[3:7]", q[3:7].tolist(),
                        f"a unit quaternion x y z w (norm {norm:.6f})")
        contacts = data["contacts"]
        if not isinstance(contacts, list):
            raise _fail(f"{path}.contacts", contacts, "a list of contacts")
        return cls(
            t=_number(f"{path}.t", data["t"], minimum=0.0),
            q=q,
            com=_vector(f"{path}.com", data["com"], 3),
            strength_ratio=_number(f"{path}.strength_ratio", data["strength_ratio"],
                                   minimum=0.0, allow_inf=True),
            clearance=_number(f"{path}.clearance", data["clearance"]),
            contacts=tuple(_contact_from_dict(c, f"{path}.contacts[{i}]")
                           for i, c in enumerate(contacts)),
        )


@dataclass(frozen=True, eq=False)
class Segment:
    """One motion of a move, every waypoint checked.

    Attributes:
        kind: ``shift`` (CoM over the support, all holds fixed), ``lift`` (the moving limb off
            its hold), ``swing`` (to above the next hold) or ``place`` (onto it).
        moving_limb: The limb that moves (None for a shift).
        stance: Index in the plan's ``stances`` of the stance the move leaves.
        support: The holds kept exact during the segment (the moving limb free).
        whitelist: The holds the moving limb may touch during the segment (its old hold while
            lifting, its new one while placing, none while swinging).
        effector_limits: The support's caps on each effector's summed normal force [N].
        waypoints: The checked configurations, in time order.
    """

    kind: str
    moving_limb: str | None
    stance: int
    support: PlanStance
    whitelist: PlanStance
    effector_limits: Mapping[str, float]
    waypoints: tuple[Waypoint, ...]

    def __post_init__(self) -> None:
        if self.kind not in SEGMENT_KINDS:
            raise _fail("kind", self.kind, f"one of {', '.join(SEGMENT_KINDS)}")
        if self.moving_limb is None:
            if self.kind != "shift":
                raise _fail("moving_limb", None, f"a limb name for a {self.kind} segment")
        elif self.moving_limb not in LIMB_NAMES:
            raise _fail("moving_limb", self.moving_limb,
                        f"null or a limb name; valid limbs: {', '.join(LIMB_NAMES)}")
        if isinstance(self.stance, bool) or not isinstance(self.stance, int) or self.stance < 0:
            raise _fail("stance", self.stance, "an index into stances (>= 0)")
        for name in ("support", "whitelist"):
            if not isinstance(getattr(self, name), PlanStance):
                raise _fail(name, getattr(self, name), "a PlanStance")
        if self.moving_limb is not None and self.support.holds[self.moving_limb] is not None:
            raise _fail(f"support.holds.{self.moving_limb}",
                        self.support.holds[self.moving_limb].to_dict(),
                        "null: the moving limb is not part of the support")
        for limb, _ in self.whitelist.items():
            if limb != self.moving_limb:
                raise _fail(f"whitelist.holds.{limb}", self.whitelist.holds[limb].to_dict(),
                            f"null: only the moving limb ({self.moving_limb}) is whitelisted")
        limits = {}
        for name, value in dict(self.effector_limits).items():
            if not isinstance(name, str) or not name:
                raise _fail("effector_limits", name, "effector names as keys")
            limits[name] = _number(f"effector_limits.{name}", value)
            if not limits[name] > 0:
                raise _fail(f"effector_limits.{name}", value, "a force cap > 0 [N]")
        object.__setattr__(self, "effector_limits", limits)
        waypoints = tuple(self.waypoints)
        if not waypoints:
            raise _fail("waypoints", [], "at least one waypoint")
        for index, waypoint in enumerate(waypoints):
            if not isinstance(waypoint, Waypoint):
                raise _fail(f"waypoints[{index}]", waypoint, "a Waypoint")
            if index and waypoint.t < waypoints[index - 1].t:
                raise _fail(f"waypoints[{index}].t", waypoint.t,
                            f"a time >= the previous waypoint's ({waypoints[index - 1].t})")
        object.__setattr__(self, "waypoints", waypoints)

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "moving_limb": self.moving_limb,
            "stance": self.stance,
            "support": self.support.to_dict(),
            "whitelist": self.whitelist.to_dict(),
            "effector_limits": dict(self.effector_limits),
            "waypoints": [waypoint.to_dict() for waypoint in self.waypoints],
        }

    @classmethod
    def from_dict(cls, data, path: str, nq: int) -> Segment:
        data = _mapping(path, data)
        _keys(path, data, ("kind", "moving_limb", "stance", "support", "whitelist",
                           "effector_limits", "waypoints"))
        if data["kind"] not in SEGMENT_KINDS:
            raise _fail(f"{path}.kind", data["kind"], f"one of {', '.join(SEGMENT_KINDS)}")
        waypoints = data["waypoints"]
        if not isinstance(waypoints, list):
            raise _fail(f"{path}.waypoints", waypoints, "a list of waypoints")
        limits = _mapping(f"{path}.effector_limits", data["effector_limits"])
        limits = {str(k): _number(f"{path}.effector_limits.{k}", v) for k, v in limits.items()}
        try:
            return cls(
                kind=data["kind"],
                moving_limb=data["moving_limb"],
                stance=data["stance"],
                support=PlanStance.from_dict(data["support"], f"{path}.support"),
                whitelist=PlanStance.from_dict(data["whitelist"], f"{path}.whitelist"),
                effector_limits=limits,
                waypoints=tuple(Waypoint.from_dict(w, f"{path}.waypoints[{i}]", nq)
                                for i, w in enumerate(waypoints)),
            )
        except PlanFileError as error:
            if error.field.startswith(path):
                raise
            raise _fail(f"{path}.{error.field}", error.value, error.expected) from error


@dataclass(frozen=True)
class PlanMove:
    """Summary of one move (one limb to its next hold).

    Attributes:
        limb: The moving limb.
        from_stance: Index of the stance it leaves.
        to_stance: Index of the stance it reaches (None when it failed).
        segments: Indices [first, last] of its segments in the plan (None when none).
        planning_time: Wall time spent planning it [s].
        status: ``planned`` or ``failed``.
        reason: Why it failed ("" when planned).
        max_strength_ratio: Largest ``lp`` strength ratio over its waypoints [-] (the least
            margin); None without waypoints.
        min_clearance: Smallest clearance over its waypoints [m]; None without waypoints.
    """

    limb: str
    from_stance: int
    to_stance: int | None
    segments: tuple[int, int] | None
    planning_time: float
    status: str = "planned"
    reason: str = ""
    max_strength_ratio: float | None = None
    min_clearance: float | None = None

    def __post_init__(self) -> None:
        if self.limb not in LIMB_NAMES:
            raise _fail("limb", self.limb, f"a limb name; valid limbs: {', '.join(LIMB_NAMES)}")
        if self.status not in MOVE_STATUSES:
            raise _fail("status", self.status, f"one of {', '.join(MOVE_STATUSES)}")
        _number("planning_time", self.planning_time, minimum=0.0)
        if self.segments is not None:
            first, last = self.segments
            if not 0 <= first <= last:
                raise _fail("segments", list(self.segments), "[first, last] with first <= last")
            object.__setattr__(self, "segments", (int(first), int(last)))

    def to_dict(self) -> dict:
        return {
            "limb": self.limb,
            "from_stance": self.from_stance,
            "to_stance": self.to_stance,
            "segments": None if self.segments is None else list(self.segments),
            "planning_time": self.planning_time,
            "status": self.status,
            "reason": self.reason,
            "max_strength_ratio": None if self.max_strength_ratio is None
            else _json_number(self.max_strength_ratio),
            "min_clearance": self.min_clearance,
        }

    @classmethod
    def from_dict(cls, data, path: str) -> PlanMove:
        data = _mapping(path, data)
        _keys(path, data, ("limb", "from_stance", "to_stance", "segments", "planning_time"),
              ("status", "reason", "max_strength_ratio", "min_clearance"))
        segments = data["segments"]
        if segments is not None:
            if (not isinstance(segments, list) or len(segments) != 2
                    or not all(isinstance(v, int) and not isinstance(v, bool) for v in segments)):
                raise _fail(f"{path}.segments", segments, "null or [first, last] indices")
            segments = tuple(segments)
        ratio = data.get("max_strength_ratio")
        clearance = data.get("min_clearance")
        try:
            return cls(
                limb=data["limb"],
                from_stance=data["from_stance"],
                to_stance=data["to_stance"],
                segments=segments,
                planning_time=_number(f"{path}.planning_time", data["planning_time"],
                                      minimum=0.0),
                status=data.get("status", "planned"),
                reason=str(data.get("reason", "")),
                max_strength_ratio=None if ratio is None else _number(
                    f"{path}.max_strength_ratio", ratio, minimum=0.0, allow_inf=True),
                min_clearance=None if clearance is None else _number(
                    f"{path}.min_clearance", clearance),
            )
        except PlanFileError as error:
            if error.field.startswith(path):
                raise
            raise _fail(f"{path}.{error.field}", error.value, error.expected) from error


# -- the plan -----------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned climb (``rung.plan/1``).

    Attributes:
        scene: Scene preset name or file the plan was made in.
        overrides: The ``--set key=value`` overrides applied to it.
        parameters: The resolved scene config, as plain data.
        mass: Robot mass [kg].
        joint_names: Names of ``q[7:]`` in every waypoint.
        stances: The stances in climb order.
        segments: The motions, in time order.
        moves: Per-move summaries (may be empty).
        complete: False for a partial plan (planning stopped at a failed move).
        failure: Why planning stopped (None when complete).
    """

    scene: str
    overrides: tuple[str, ...]
    parameters: Mapping
    mass: float
    joint_names: tuple[str, ...]
    stances: tuple[PlanStance, ...]
    segments: tuple[Segment, ...]
    moves: tuple[PlanMove, ...] = ()
    complete: bool = True
    failure: str | None = None
    format: str = field(default=FORMAT)

    def __post_init__(self) -> None:
        if self.format != FORMAT:
            raise _fail("format", self.format, f"{FORMAT!r}")
        if not isinstance(self.scene, str) or not self.scene:
            raise _fail("scene.name", self.scene, "a scene preset name or file")
        overrides = tuple(self.overrides)
        for index, item in enumerate(overrides):
            if not isinstance(item, str) or "=" not in item:
                raise _fail(f"scene.overrides[{index}]", item, "a 'key.path=value' string")
        object.__setattr__(self, "overrides", overrides)
        if not isinstance(self.parameters, Mapping):
            raise _fail("scene.parameters", self.parameters, "an object")
        object.__setattr__(self, "mass", _number("mass", self.mass))
        if not self.mass > 0:
            raise _fail("mass", self.mass, "a mass > 0 [kg]")
        names = tuple(self.joint_names)
        if not names or not all(isinstance(n, str) and n for n in names):
            raise _fail("joint_names", list(names), "a non-empty list of joint names")
        if len(set(names)) != len(names):
            repeated = next(n for n in names if names.count(n) > 1)
            raise _fail("joint_names", repeated, "each joint named once")
        object.__setattr__(self, "joint_names", names)
        stances = tuple(self.stances)
        for index, stance in enumerate(stances):
            if not isinstance(stance, PlanStance):
                raise _fail(f"stances[{index}]", stance, "a PlanStance")
        if not stances:
            raise _fail("stances", [], "at least the start stance")
        object.__setattr__(self, "stances", stances)
        segments = tuple(self.segments)
        nq = 7 + len(names)
        for index, segment in enumerate(segments):
            if not isinstance(segment, Segment):
                raise _fail(f"segments[{index}]", segment, "a Segment")
            if segment.stance >= len(stances):
                raise _fail(f"segments[{index}].stance", segment.stance,
                            f"an index into stances (0..{len(stances) - 1})")
            for k, waypoint in enumerate(segment.waypoints):
                if len(waypoint.q) != nq:
                    raise _fail(f"segments[{index}].waypoints[{k}].q", len(waypoint.q),
                                f"{nq} values (7 base + {len(names)} joints)")
        for index in range(1, len(segments)):
            previous, current = segments[index - 1].waypoints[-1], segments[index].waypoints[0]
            if current.t < previous.t:
                raise _fail(f"segments[{index}].waypoints[0].t", current.t,
                            f"a time >= the end of segments[{index - 1}] ({previous.t})")
        object.__setattr__(self, "segments", segments)
        moves = tuple(self.moves)
        for index, move in enumerate(moves):
            if not isinstance(move, PlanMove):
                raise _fail(f"moves[{index}]", move, "a PlanMove")
        object.__setattr__(self, "moves", moves)
        if not isinstance(self.complete, bool):
            raise _fail("complete", self.complete, "true or false")
        if self.failure is not None and not isinstance(self.failure, str):
            raise _fail("failure", self.failure, "null or a string")

    @property
    def nq(self) -> int:
        return 7 + len(self.joint_names)

    @property
    def duration(self) -> float:
        """Time of the last waypoint [s] (0 for a plan without segments)."""
        return self.segments[-1].waypoints[-1].t if self.segments else 0.0

    def waypoints(self) -> list[tuple[int, int, Waypoint]]:
        """(segment index, waypoint index, waypoint) of every waypoint, in time order."""
        return [(i, k, w) for i, s in enumerate(self.segments) for k, w in enumerate(s.waypoints)]

    def to_dict(self) -> dict:
        return {
            "format": self.format,
            "scene": {"name": self.scene, "overrides": list(self.overrides),
                      "parameters": _plain(self.parameters)},
            "mass": self.mass,
            "joint_names": list(self.joint_names),
            "stances": [stance.to_dict() for stance in self.stances],
            "segments": [segment.to_dict() for segment in self.segments],
            "moves": [move.to_dict() for move in self.moves],
            "complete": self.complete,
            "failure": self.failure,
        }

    @classmethod
    def from_dict(cls, data) -> Plan:
        """Validate plain data (decoded JSON); raise :class:`PlanFileError` naming the field."""
        data = _mapping("<plan>", data)
        if "format" not in data:
            raise _fail("format", None, f"{FORMAT!r} (missing: is this a rung plan file?)")
        if data["format"] != FORMAT:
            raise _fail("format", data["format"], f"{FORMAT!r}")
        _keys("", data, ("format", "scene", "mass", "joint_names", "stances", "segments"),
              ("moves", "complete", "failure"))
        scene = _mapping("scene", data["scene"])
        _keys("scene", scene, ("name", "overrides", "parameters"))
        if not isinstance(scene["name"], str) or not scene["name"]:
            raise _fail("scene.name", scene["name"], "a scene preset name or file")
        overrides = scene["overrides"]
        if not isinstance(overrides, list):
            raise _fail("scene.overrides", overrides, "a list of 'key.path=value' strings")
        parameters = _mapping("scene.parameters", scene["parameters"])
        names = data["joint_names"]
        if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
            raise _fail("joint_names", names, "a list of joint names")
        stances = data["stances"]
        if not isinstance(stances, list):
            raise _fail("stances", stances, "a list of stances")
        segments = data["segments"]
        if not isinstance(segments, list):
            raise _fail("segments", segments, "a list of segments")
        moves = data.get("moves", [])
        if not isinstance(moves, list):
            raise _fail("moves", moves, "a list of moves")
        complete = data.get("complete", True)
        if not isinstance(complete, bool):
            raise _fail("complete", complete, "true or false")
        nq = 7 + len(names)
        return cls(
            scene=scene["name"],
            overrides=tuple(overrides),
            parameters=dict(parameters),
            mass=_number("mass", data["mass"]),
            joint_names=tuple(names),
            stances=tuple(PlanStance.from_dict(s, f"stances[{i}]") for i, s in enumerate(stances)),
            segments=tuple(Segment.from_dict(s, f"segments[{i}]", nq)
                           for i, s in enumerate(segments)),
            moves=tuple(PlanMove.from_dict(m, f"moves[{i}]") for i, m in enumerate(moves)),
            complete=complete,
            failure=data.get("failure"),
        )


def _plain(value):
    """Mappings and sequences as JSON-ready dicts and lists."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def load_plan(path: str | Path) -> Plan:
    """Read and validate a ``rung.plan/1`` file.

    Raises:
        PlanFileError: a field is malformed (the message starts with the file and names the
            field's path), or, as :class:`~planner.errors.UnreadablePlanFileError`, the file
            cannot be read as JSON (missing, too large, not UTF-8, malformed, nested too
            deeply, or holding ``NaN``, ``Infinity`` or a number that overflows a double).
    """
    path = Path(path)
    data = read_json(path, UnreadablePlanFileError, "plan file", max_bytes=MAX_PLAN_BYTES)
    try:
        return Plan.from_dict(data)
    except PlanFileError as error:
        located = PlanFileError(error.field, error.value, error.expected)
        located.args = (f"{path}: {error}",)
        raise located from error


def save_plan(plan: Plan, path: str | Path) -> Path:
    """Write ``plan`` as JSON (UTF-8); returns the path."""
    if not isinstance(plan, Plan):
        raise PlanFileError("plan", type(plan).__name__, "a planner.Plan")
    path = Path(path)
    try:
        path.write_text(json.dumps(plan.to_dict(), indent=1) + "\n", encoding="utf-8")
    except OSError as error:
        raise PlanFileError("path", str(path), "a writable file path",
                            detail=error.strerror or str(error)) from error
    return path
