"""The replay's clock: the plan's waypoints with the finger pauses (and, with force control,
the load-transfer pauses) inserted, and the phases (settle, unload, open, track, close, load,
final) that say what the fingers do and which limbs must hold which object; every knot names
the waypoint whose contacts the commanded loads are (see :mod:`sim.replay`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from sim.replay_verdicts import ReplaySettings


@dataclass(frozen=True)
class Phase:
    """One stretch of the replay: which segment, what the fingers do, which limbs must
    hold which object, and the plan times it tracks.

    ``releasing`` is the limb an ``unload`` phase takes the load off: it is still in
    ``support`` (its pad must stay where the plan has it), but it may stop touching its hold
    (the lift that follows is planned, and certified, on the support without it).
    """

    name: str
    segment: int
    start: float
    end: float
    support: Mapping[str, str]
    hands: Mapping[str, str]  # hand -> "hold", "open" or "plan"
    releasing: str | None = None


#: The knot of the final stance: the plan's last configuration with every limb of the final
#: stance holding, the limb the last segment placed included (its contacts come from the
#: scene, as no plan waypoint has them).
FINAL_STANCE = (-1, -1)


def hold_name(scene, hold) -> str:
    return "ground" if hold.ground else scene.rung(hold.rung).name


def support_of(scene, stance) -> dict[str, str]:
    return {limb: hold_name(scene, hold) for limb, hold in stance.items()}


def plan_moves(plan) -> list[tuple[str | None, int, int]]:
    """(limb, first segment, last segment) of each move: the plan's ``moves`` when they
    cover the segments, else consecutive segments of one limb from one stance (a shift
    joins the move after it)."""
    if plan.moves and all(m.segments is not None for m in plan.moves):
        covered = sorted(i for m in plan.moves for i in range(m.segments[0], m.segments[1] + 1))
        if covered == list(range(len(plan.segments))):
            return [(m.limb, m.segments[0], m.segments[1]) for m in plan.moves]
    moves: list[tuple[str | None, int, int]] = []
    first = 0
    for index, segment in enumerate(plan.segments):
        following = plan.segments[index + 1] if index + 1 < len(plan.segments) else None
        if segment.moving_limb is None:
            continue  # a shift joins the next segment's move
        if following is not None and (following.moving_limb == segment.moving_limb
                                      and following.stance == segment.stance):
            continue
        moves.append((segment.moving_limb, first, index))
        first = index + 1
    if first < len(plan.segments):  # trailing shifts: a move without a limb
        moves.append((None, first, len(plan.segments) - 1))
    return moves


def _limbs(stance) -> frozenset[str]:
    return frozenset(limb for limb, _ in stance.items())


class Timeline:
    """The plan's waypoints on the replay's clock, with the finger pauses inserted."""

    def __init__(self, scene, plan, settings: ReplaySettings) -> None:
        hands = [name for name, limb in scene.robot.limbs.items() if limb.is_hand]
        segments = plan.segments
        first = segments[0]
        start_stance = plan.stances[first.stance]
        state = {h: ("hold" if start_stance.holds[h] is not None
                     and not start_stance.holds[h].ground else "plan") for h in hands}
        #: hand -> the plan's finger values it closes around (shape (nq,) plan q to read)
        self.grasp_q: dict[str, list[tuple[float, np.ndarray]]] = {
            h: [(-math.inf, first.waypoints[0].q)] for h in hands
        }
        #: hand -> the rung (index, or None) of each of those grasps
        self.grasp_rung: dict[str, list[int | None]] = {
            h: [None if start_stance.holds[h] is None or start_stance.holds[h].ground
                else start_stance.holds[h].rung] for h in hands
        }
        times: list[float] = []
        plan_times: list[float] = []
        qs: list[np.ndarray] = []
        knots: list[tuple[int, int]] = []  # (segment, waypoint) whose contacts load there
        phases: list[Phase] = []
        clock = 0.0
        offset = 0.0  # replay time minus plan time
        w0 = first.waypoints[0]

        def hold(q: np.ndarray, plan_t: float, duration: float, start: tuple[int, int],
                 end: tuple[int, int] | None = None) -> None:
            """Hold ``q``; the commanded contact loads move from waypoint ``start``'s to
            ``end``'s (a load transfer) over the pause."""
            nonlocal clock, offset
            times.extend([clock, clock + duration])
            plan_times.extend([plan_t, plan_t])
            qs.extend([q, q])
            knots.extend([start, start if end is None else end])
            clock += duration
            offset += duration

        transfer = settings.load_time if settings.control == "force" else 0.0

        start_support = support_of(scene, start_stance)
        offset = -w0.t
        hold(w0.q, w0.t, settings.settle_time, (0, 0))
        phases.append(Phase("settle", 0, 0.0, clock, start_support, dict(state)))
        for index, segment in enumerate(segments):
            support = support_of(scene, segment.support)
            limb = segment.moving_limb
            first_knot = (index, 0)
            previous = segments[index - 1] if index > 0 else None
            if transfer > 0 and previous is not None and (
                    _limbs(previous.support) != _limbs(segment.support)):
                # the load moves from the previous segment's end to this segment's start,
                # while every limb of either support holds
                begin = clock
                w = segment.waypoints[0]
                hold(w.q, w.t, transfer, (index - 1, len(previous.waypoints) - 1), first_knot)
                both = support_of(scene, previous.support) | support
                if previous.kind == "place":
                    both |= support_of(scene, previous.whitelist)
                if limb is not None and segment.kind == "lift":
                    both |= support_of(scene, segment.whitelist)
                unloading = limb is not None and segment.kind == "lift"
                phases.append(Phase("unload" if unloading else "load", index, begin, clock,
                                    both, dict(state), limb if unloading else None))
            if limb in hands and state[limb] == "hold":
                begin = clock
                hold(segment.waypoints[0].q, segment.waypoints[0].t, settings.finger_time,
                     first_knot)
                state[limb] = "open"
                phases.append(Phase("open", index, begin, clock, support, dict(state)))
            begin = clock
            for k, waypoint in enumerate(segment.waypoints):
                t = waypoint.t + offset
                if times and t < times[-1]:
                    t = times[-1]
                times.append(t)
                plan_times.append(waypoint.t)
                qs.append(waypoint.q)
                knots.append((index, k))
            clock = times[-1]
            phases.append(Phase("track", index, begin, clock, support, dict(state)))
            following = segments[index + 1] if index + 1 < len(segments) else None
            if limb in hands and state[limb] == "open" and (
                following is None or following.support.holds[limb] is not None
            ):
                # close around the plan's grasp: the first later waypoint that holds with it
                grasp = segment.waypoints[-1].q
                arrival = segment.whitelist.holds.get(limb)
                for later in segments[index + 1:]:
                    if later.support.holds[limb] is not None:
                        grasp = later.waypoints[0].q
                        arrival = later.support.holds[limb]
                        break
                self.grasp_rung[limb].append(
                    None if arrival is None or arrival.ground else arrival.rung)
                begin = clock
                last = segment.waypoints[-1]
                hold(last.q, last.t, settings.finger_time,
                     (index, len(segment.waypoints) - 1))
                state[limb] = "hold"
                self.grasp_q[limb].append((begin, grasp))
                phases.append(Phase("close", index, begin, clock, support, dict(state)))
        last_segment = segments[-1]
        #: limb -> plan hold of the stance the plan ends in: the last segment's support and,
        #: after a place, the placed limb on its new hold
        self.final_holds = dict(last_segment.support.items())
        if last_segment.kind == "place":
            self.final_holds.update(last_segment.whitelist.items())
        final_support = {limb: hold_name(scene, hold_)
                         for limb, hold_ in self.final_holds.items()}
        last = last_segment.waypoints[-1]
        end = (len(segments) - 1, len(last_segment.waypoints) - 1)
        if transfer > 0 and last_segment.kind == "place":
            # the load moves onto the final stance, the placed limb included, as it does
            # between any two supports (a place's own waypoints load only the support it
            # kept: without this the placed limb carried nothing in the final hold)
            begin = clock
            hold(last.q, last.t, transfer, end, FINAL_STANCE)
            phases.append(Phase("load", len(segments) - 1, begin, clock, final_support,
                                dict(state)))
            end = FINAL_STANCE
        begin = clock
        hold(last.q, last.t, settings.final_hold, end)
        phases.append(Phase("final", len(segments) - 1, begin, clock, final_support,
                             dict(state)))
        self.times = np.array(times)
        self.plan_times = np.array(plan_times)
        self.q = np.array(qs)
        #: (segment, waypoint) of every knot: whose contacts the commanded loads are
        self.knots = knots
        self.phases = phases
        self.duration = clock

    def phase_at(self, t: float, hint: int) -> int:
        index = hint
        while index + 1 < len(self.phases) and t >= self.phases[index].end - 1e-12:
            index += 1
        return index

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(planned q, its time derivative over the interval, plan time) at replay time
        ``t``; the derivative's base part is left as a plain difference [1/s]."""
        times = self.times
        if t <= times[0]:
            return self.q[0], np.zeros(self.q.shape[1]), self.plan_times[0]
        if t >= times[-1]:
            return self.q[-1], np.zeros(self.q.shape[1]), self.plan_times[-1]
        k = int(np.searchsorted(times, t, side="right")) - 1
        span = times[k + 1] - times[k]
        if span <= 0:
            return self.q[k + 1], np.zeros(self.q.shape[1]), self.plan_times[k + 1]
        s = (t - times[k]) / span
        q = self.q[k] + s * (self.q[k + 1] - self.q[k])
        q[3:7] /= np.linalg.norm(q[3:7])
        rate = (self.q[k + 1] - self.q[k]) / span
        plan_t = self.plan_times[k] + s * (self.plan_times[k + 1] - self.plan_times[k])
        return q, rate, float(plan_t)

    def grasp(self, hand: str, t: float) -> np.ndarray:
        """The plan configuration whose finger values ``hand`` closes around at ``t``."""
        return self.grasp_entry(hand, t)[1]

    def grasp_entry(self, hand: str, t: float) -> tuple[int, np.ndarray, int | None]:
        """(index, plan configuration, rung index or None) of ``hand``'s grasp at ``t``."""
        chosen = 0
        for index, (begin, _) in enumerate(self.grasp_q[hand]):
            if t >= begin - 1e-12:
                chosen = index
        return chosen, self.grasp_q[hand][chosen][1], self.grasp_rung[hand][chosen]

    def knot_weights(self, t: float) -> tuple[tuple[int, int], tuple[int, int], float]:
        """The two knots around replay time ``t`` and the weight of the second [-]."""
        times = self.times
        if t <= times[0]:
            return self.knots[0], self.knots[0], 0.0
        if t >= times[-1]:
            return self.knots[-1], self.knots[-1], 0.0
        k = int(np.searchsorted(times, t, side="right")) - 1
        span = times[k + 1] - times[k]
        s = 1.0 if span <= 0 else (t - times[k]) / span
        return self.knots[k], self.knots[k + 1], float(s)
