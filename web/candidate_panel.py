"""The candidate-pose panel: a stance chosen limb by limb and rung by rung, the IK's ranked
candidates and a stepper through them with each one's metrics."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from scenes import LIMBS, OnGround, OnRung, Scene, Stance

FREE = "free"
GROUND = "ground"
#: Largest offset along a rung the panel offers [m] (the default ladder is 0.6 m wide).
ALONG_RANGE = 0.2


def hold_options(scene: Scene) -> tuple[str, ...]:
    """Dropdown choices for one limb: free, ground (when the scene has one), rungs 1..N."""
    options = [FREE]
    if scene.ground is not None:
        options.append(GROUND)
    options.extend(str(rung.index) for rung in scene.rungs)
    return tuple(options)


def default_stance(scene: Scene) -> Stance:
    """Hands on rung 6 and feet on rung 2 when the ladder has them, else feet on the ground."""
    if len(scene.rungs) >= 6:
        return Stance(OnRung(6), OnRung(6), OnRung(2), OnRung(2))
    if scene.rungs:
        top = len(scene.rungs)
        return Stance(OnRung(top), OnRung(top), OnGround(), OnGround())
    return Stance(left_foot=OnGround(), right_foot=OnGround())


def hold_text(hold) -> str:
    if hold is None:
        return FREE
    if isinstance(hold, OnGround):
        return GROUND
    return str(hold.index)


def stance_text(choices: dict[str, str], along: dict[str, float] | None = None) -> str:
    """Dropdown values (limb -> FREE, GROUND or a rung number) as a stance string; a rung
    hold gets ``@ALONG`` when ``along`` gives its limb a non-zero offset along the rung [m]."""
    along = along or {}
    parts = []
    for limb, value in choices.items():
        if value == FREE:
            continue
        offset = float(along.get(limb, 0.0))
        if value != GROUND and offset != 0.0:
            value = f"{value}@{offset:g}"
        parts.append(f"{limb}={value}")
    return ",".join(parts) if parts else ""


def _number(value: float, scale: float = 1.0, digits: int = 3) -> str:
    return f"{value * scale:.{digits}f}" if math.isfinite(value) else "inf"


def candidates_markdown(solutions: Sequence, current: int | None) -> str:
    """A table of the candidates: rank, accepted, strength ratio, clearance, reason."""
    if not solutions:
        return "no candidates yet: choose holds and press **Solve**"
    lines = ["| # | ok | ratio | clearance [mm] | reason |", "|---|---|---|---|---|"]
    for index, solution in enumerate(solutions):
        mark = f"**{index + 1}**" if index == current else str(index + 1)
        reason = (solution.reason or "accepted").replace("|", "/")
        if len(reason) > 120:
            reason = reason[:117] + "..."
        lines.append(
            f"| {mark} | {'yes' if solution.success else 'no'} | "
            f"{_number(solution.strength_ratio)} | {_number(solution.clearance, 1e3, 1)} | "
            f"{reason} |"
        )
    return "\n".join(lines)


class CandidatePanel:
    """GUI controls of the candidate viewer.

    Args:
        server: The caller's ``viser.ViserServer``.
        scene: The scene (its rungs and ground give the choices).
        on_solve: Called with (stance string, candidate count) when Solve is pressed.
        on_select: Called with a candidate index (0-based) when the stepper moves.
    """

    def __init__(self, server, scene: Scene, *, on_solve: Callable[[str, int], None],
                 on_select: Callable[[int], None]) -> None:
        self._on_select = on_select
        self._updating = False
        options = hold_options(scene)
        start = default_stance(scene)
        with server.gui.add_folder("Candidate poses"):
            self.holds = {}
            #: Per limb: the hold's offset along its rung [m] (0: the default place).
            self.along = {}
            for limb in LIMBS:
                self.holds[limb] = server.gui.add_dropdown(
                    limb.replace("_", " "), options,
                    initial_value=hold_text(start.hold_of(limb)))
                self.along[limb] = server.gui.add_number(
                    f"{limb.replace('_', ' ')} along [m]", initial_value=0.0, min=-ALONG_RANGE,
                    max=ALONG_RANGE, step=0.01)
            self.count = server.gui.add_number("candidates", initial_value=4, min=1, max=12,
                                               step=1)
            self.solve_button = server.gui.add_button("Solve")
            self.status = server.gui.add_markdown("")
            self.index = server.gui.add_slider("candidate", min=1, max=2, step=1,
                                               initial_value=1, disabled=True)
            buttons = server.gui.add_button_group("step", ("previous", "next"))
            self.table = server.gui.add_markdown(candidates_markdown([], None))

        @self.solve_button.on_click
        def _(event) -> None:
            choices = {limb: str(dropdown.value) for limb, dropdown in self.holds.items()}
            along = {limb: float(number.value) for limb, number in self.along.items()}
            on_solve(stance_text(choices, along), int(self.count.value))

        @self.index.on_update
        def _(event) -> None:
            if not self._updating:
                on_select(int(self.index.value) - 1)

        @buttons.on_click
        def _(event) -> None:
            step = 1 if buttons.value == "next" else -1
            target = int(self.index.value) + step
            if 1 <= target <= int(self.index.max):
                self.index.value = target  # fires the slider's update

    def show_solving(self, text: str) -> None:
        self.status.content = text

    def show_candidates(self, solutions: Sequence, current: int | None, status: str) -> None:
        self._updating = True
        try:
            count = len(solutions)
            self.index.disabled = count <= 1
            self.index.max = max(2, count)
            if current is not None:
                self.index.value = current + 1
            self.table.content = candidates_markdown(solutions, current)
            self.status.content = status
        finally:
            self._updating = False

    def show_stance(self, stance: Stance) -> None:
        """Set the dropdowns and offsets to ``stance``."""
        for limb, dropdown in self.holds.items():
            hold = stance.hold_of(limb)
            dropdown.value = hold_text(hold)
            self.along[limb].value = hold.along if isinstance(hold, OnRung) else 0.0
