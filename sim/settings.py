"""Physics settings of a PyBullet run, stated in every report."""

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
        drift_limit: Largest base displacement of a pose that held [m] (5 cm).
        fall_limit: Displacement at which the run stops early as fallen [m].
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
            "position_gain",
            "velocity_gain",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise SimInputError(f"SimSettings.{name} must be a number > 0, got {value!r}")
        if (
            isinstance(self.finger_squeeze, bool)
            or not isinstance(self.finger_squeeze, (int, float))
            or self.finger_squeeze < 0
        ):
            raise SimInputError(
                f"SimSettings.finger_squeeze must be >= 0, got {self.finger_squeeze!r}"
            )
        for name in ("solver_iterations", "sample_every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise SimInputError(f"SimSettings.{name} must be an integer >= 1, got {value!r}")
        if self.fall_limit < self.drift_limit:
            raise SimInputError(
                f"SimSettings.fall_limit ({self.fall_limit}) must be >= drift_limit "
                f"({self.drift_limit})"
            )

    def to_dict(self) -> dict:
        return asdict(self)
