"""The plan panel: a timeline slider with play and pause, the moves with their metrics, a jump
to any move, and the replay's predicted and measured strength ratios when given."""

from __future__ import annotations

import html
import math
from collections.abc import Callable, Sequence

from web.playback import MoveSummary, Replay, ReplaySegment, Timeline


def _ratio(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:.3f}" if math.isfinite(value) else "inf"


def _force_gap(item: ReplaySegment) -> str:
    if item.force_gap is None or item.force_gap_median is None:
        return "-"
    return f"{item.force_gap_median:.0f} / {item.force_gap:.0f} {item.force_gap_limb or ''}"


def moves_markdown(moves: Sequence[MoveSummary], current: int | None) -> str:
    """The moves as a table: limb, time span, worst strength ratio, least clearance, status."""
    lines = ["| move | limb | t [s] | worst ratio | min clearance [mm] | planning [s] | status |",
             "|---|---|---|---|---|---|---|"]
    for move in moves:
        mark = f"**{move.index + 1}**" if move.index == current else str(move.index + 1)
        status = move.status + (f": {move.reason}" if move.reason else "")
        planning = "-" if move.planning_time is None else f"{move.planning_time:.2f}"
        lines.append(
            f"| {mark} | {move.limb or 'shift'} | {move.start:.2f}-{move.end:.2f} | "
            f"{_ratio(move.worst_ratio)} | {move.min_clearance * 1e3:.1f} | {planning} | "
            f"{status.replace('|', '/')} |"
        )
    return "\n".join(lines)


def replay_markdown(timeline: Timeline, replay: Replay) -> str:
    """The replay's verdict, then predicted (plan) and measured (physics) strength ratios per
    replayed segment."""
    torque = ("" if replay.finger_torque is None
              else f" at finger torque {replay.finger_torque:g} N m")
    verdict = "completed" if replay.completed else "did not complete"
    lines = [f"Replay{torque}: {verdict}: {html.escape(replay.reason)}", "",
             "| segment | kind | limb | predicted | at torque | measured (max) | median | "
             "friction need | friction used | force gap [N] median / peak | status |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for item in replay.segments:
        segment = timeline.plan.segments[item.segment]
        status = item.status + (f": {item.reason}" if item.reason else "")
        lines.append(
            f"| {item.segment + 1} | {segment.kind} | {segment.moving_limb or '-'} | "
            f"{_ratio(item.predicted)} | {_ratio(item.predicted_at_torque)} | "
            f"{_ratio(item.measured)} | {_ratio(item.measured_median)} | "
            f"{_ratio(item.friction_need)} | {_ratio(item.friction_used)} | "
            f"{_force_gap(item)} | {html.escape(status).replace('|', '/') or '-'} |"
        )
    return "\n".join(lines)


class PlanPanel:
    """GUI controls of plan playback.

    Args:
        server: The caller's ``viser.ViserServer``.
        timeline: The plan's timeline, or None when the plan could not be read.
        error: The plan's error, shown in the page ("" when there is none).
        replay: The replay result to compare (None without one).
        replay_error: The replay file's error ("" when there is none).
        on_step: Called with a timeline index when the slider moves.
        on_play: Called with True (play) or False (pause).
    """

    def __init__(self, server, timeline: Timeline | None, *, error: str = "",
                 replay: Replay | None = None, replay_error: str = "",
                 on_step: Callable[[int], None], on_play: Callable[[bool], None],
                 title: str = "Plan") -> None:
        self.timeline = timeline
        self._updating = False
        with server.gui.add_folder(title):
            if error:
                self.error = server.gui.add_markdown(f"**The plan could not be read:** {error}")
            if timeline is None:
                self.slider = None
                return
            plan = timeline.plan
            state = "complete" if plan.complete else f"partial: {plan.failure or 'no reason'}"
            server.gui.add_markdown(
                f"{len(plan.segments)} segments, {len(timeline)} waypoints, "
                f"{timeline.duration:.2f} s, {len(timeline.moves)} moves ({state})"
            )
            self.slider = server.gui.add_slider("waypoint", min=1, max=max(2, len(timeline)),
                                                step=1, initial_value=1,
                                                disabled=len(timeline) < 2)
            self.play = server.gui.add_button("play")
            self.speed = server.gui.add_number("speed [x real time]", initial_value=1.0,
                                               min=0.1, max=20.0, step=0.1)
            labels = tuple(move.label for move in timeline.moves)
            self.jump = (server.gui.add_dropdown("jump to move", labels,
                                                 initial_value=labels[0])
                         if labels else None)
            self.where = server.gui.add_markdown("")
            self.moves = server.gui.add_markdown(moves_markdown(timeline.moves, None))
            if replay_error:
                server.gui.add_markdown(f"**The replay could not be read:** {replay_error}")
            self.replay_table = None
            if replay is not None:
                self.replay_table = server.gui.add_markdown(replay_markdown(timeline, replay))

        @self.slider.on_update
        def _(event) -> None:
            if not self._updating:
                on_step(int(self.slider.value) - 1)

        @self.play.on_click
        def _(event) -> None:
            on_play(self.play.label == "play")

        if self.jump is not None:
            @self.jump.on_update
            def _(event) -> None:
                if self._updating:
                    return
                move = labels.index(str(self.jump.value))
                on_step(timeline.moves[move].entries[0])

    @property
    def speed_factor(self) -> float:
        return float(self.speed.value) if self.timeline is not None else 1.0

    def show_playing(self, playing: bool) -> None:
        if self.timeline is not None:
            self.play.label = "pause" if playing else "play"

    def show_index(self, index: int) -> None:
        """Follow the shown waypoint: slider, jump dropdown and highlighted move."""
        if self.timeline is None:
            return
        self._updating = True
        try:
            self.slider.value = index + 1
            move = self.timeline.entries[index].move
            if self.jump is not None and move >= 0:
                self.jump.value = self.timeline.moves[move].label
            self.where.content = self.timeline.label(index)
            self.moves.content = moves_markdown(self.timeline.moves, move if move >= 0 else None)
        finally:
            self._updating = False
