"""Physics settings and held/fell thresholds of a PyBullet run, stated in every report."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from sim.errors import SimInputError


@dataclass(frozen=True)
class SimSettings:
    """How a pose is simulated.

    Attributes:
        time_step: Physics step [s] (the paper's ODE setup used 1 ms).
        solver_iterations: Constraint solver iterations per step.
        pin_time: Time the base stays pinned while the joint servos and fingers settle [s].
        hold_time: Time after the base is released before the verdict [s].
        drift_limit: Largest base displacement of a pose that held [m] (5 cm: servo sag and
            contact settling stay below 1 cm in held runs; a fall moves it 10s of cm).
        fall_limit: Displacement at which the run stops early as fallen [m].
        slip_distance: A holding limb whose pad ends farther than this from where it started
            has slipped, and the pose did not hold [m] (2 cm: half a rung diameter).
        lost_after: A holding limb that touches nothing of its hold for this long has lost
            it, and the pose did not hold [s] (0.1 s: longer than a contact's flicker).
        sample_every: Steps between samples of contacts and the online strength ratio.
        position_gain: PyBullet position-control gain of the joint servos [-].
        velocity_gain: PyBullet velocity-control gain of the joint servos [-].
        finger_squeeze: How far beyond the pose each finger joint is driven, so fingers press
            on their rung up to their torque limit [rad].
    """

    time_step: float = 1e-3
    solver_iterations: int = 100
    pin_time: float = 0.3
    hold_time: float = 2.0
    drift_limit: float = 0.05
    fall_limit: float = 0.25
    slip_distance: float = 0.02
    lost_after: float = 0.1
    sample_every: int = 20
    position_gain: float = 1.0
    velocity_gain: float = 1.0
    finger_squeeze: float = 0.5

    def __post_init__(self) -> None:
        for name in (
            "time_step",
            "pin_time",
            "hold_time",
            "drift_limit",
            "fall_limit",
            "slip_distance",
            "lost_after",
            "position_gain",
            "velocity_gain",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise SimInputError.for_field(f"SimSettings.{name}", value, "a number > 0")
        if (
            isinstance(self.finger_squeeze, bool)
            or not isinstance(self.finger_squeeze, (int, float))
            or self.finger_squeeze < 0
        ):
            raise SimInputError.for_field("SimSettings.finger_squeeze", self.finger_squeeze,
                                          "a number >= 0 [rad]")
        for name in ("solver_iterations", "sample_every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise SimInputError.for_field(f"SimSettings.{name}", value, "an integer >= 1")
        if self.fall_limit < self.drift_limit:
            raise SimInputError.for_field("SimSettings.fall_limit", self.fall_limit,
                                          f"at least drift_limit ({self.drift_limit} m)")

    def to_dict(self) -> dict:
        return asdict(self)

    def describe(self) -> list[tuple[str, str, str]]:
        """(name, value with unit, reason) of every setting, for a report's table."""
        return [
            ("time_step", f"{self.time_step * 1e3:g} ms", "the paper's ODE setup used 1 ms"),
            ("solver_iterations", f"{self.solver_iterations}",
             "per-step budget (contact forces not fully converged: see the README)"),
            ("pin_time", f"{self.pin_time:g} s", "servos and fingers settle while pinned"),
            ("hold_time", f"{self.hold_time:g} s", "time held after release before the verdict"),
            ("drift_limit", f"{self.drift_limit * 100:g} cm", "held: base within this"),
            ("fall_limit", f"{self.fall_limit * 100:g} cm", "the run stops early as fallen"),
            ("slip_distance", f"{self.slip_distance * 100:g} cm", "a pad moved this far slipped"),
            ("lost_after", f"{self.lost_after:g} s", "a limb off its hold this long lost it"),
            ("sample_every", f"{self.sample_every} steps", "contacts and lp sampled"),
            ("position_gain", f"{self.position_gain:g}", "servo stiffness (PyBullet kp)"),
            ("velocity_gain", f"{self.velocity_gain:g}", "servo damping (PyBullet kd)"),
            ("finger_squeeze", f"{self.finger_squeeze:g} rad",
             "fingers driven past the pose press on the rung up to their torque"),
        ]
