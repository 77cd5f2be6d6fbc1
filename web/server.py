"""The viewer application: explicit state over a viser server the caller created.

:class:`ViewerApp` draws a scene, solves and steps through IK candidates, plays a plan, and
re-evaluates every estimator when the user drags the CoM or moves a joint. GUI callbacks and
tests call the same methods (``solve``, ``select_candidate``, ``select_waypoint``, ``set_joint``,
``drag_com``, ``play``); :meth:`ViewerApp.state` returns a frozen snapshot of what is shown.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from scenes import GRAVITY, ContactExtractionError, Scene, Stance
from stability import StabilityError
from web.candidate_panel import CandidatePanel, default_stance
from web.contact_view import FORCE_SCALE, ContactView
from web.evaluation import MINKOWSKI_BUDGET, PoseEvaluation, SupportModel
from web.plan_panel import PlanPanel
from web.playback import Replay, Timeline, configuration_map
from web.pose_panel import PosePanel
from web.robot_view import RobotView
from web.scene_view import SceneView
from web.verdict_panel import VerdictPanel

logger = logging.getLogger(__name__)

#: Updates kept for the latency median shown in the panel.
LATENCY_WINDOW = 50
#: The robot's opacity at start: the CoM and the force arrows under the soles show through.
ROBOT_OPACITY = 0.7
#: Playback frame period [s].
PLAY_PERIOD = 0.05
#: Clearance probe: pairs farther apart than this are not reported [m] (0.9 ms a check at
#: 5 cm, 2.2 ms at 20 cm).
CLEARANCE_PROBE = 0.05
#: The explicit Minkowski sum is built once a pose has stayed this long [s], so a dragged
#: slider does not queue qhull runs.
MINKOWSKI_SETTLE = 0.3


@dataclass(frozen=True)
class UpdateTiming:
    """One update: its wall time [s] (kinematics, contacts, estimators, drawing and queuing the
    messages), the estimators' share of it [s], and the CPU time of the updating thread [s]
    (what the update costs when the machine is shared)."""

    kind: str
    total: float
    evaluation: float
    cpu: float = 0.0


@dataclass(frozen=True, eq=False)
class ViewState:
    """A snapshot of what the viewer shows.

    Attributes:
        source: ``candidate``, ``waypoint``, ``edited`` or ``none``.
        label: The pose's origin in words (the panel's heading).
        stance: The stance whose contacts support the pose, as a stance string.
        q: Configuration shown, shape (nq,), the scene's joint order.
        com: CoM evaluated, shape (3,) [m] (the dragged one, if dragged).
        com_dragged: Whether ``com`` is the dragged CoM rather than the pose's.
        verdicts: Method -> the panel's text (``stable 0.206``, ``refused: ...``).
        lp_ratio: lp's strength ratio (None without a verdict).
        com_in_region: Whether the CoM's projection lies in the feasible CoM polygon.
        candidate_index: Shown candidate (0-based) or None.
        candidate_count: Candidates solved.
        waypoint_index: Shown plan waypoint (0-based timeline index) or None.
        playing: Whether the plan is playing.
        plan_error: The plan file's error ("" when none).
        last_update: Timing of the last update (None before the first).
    """

    source: str
    label: str
    stance: str
    q: np.ndarray | None
    com: np.ndarray | None
    com_dragged: bool
    verdicts: dict
    lp_ratio: float | None
    com_in_region: bool
    candidate_index: int | None
    candidate_count: int
    waypoint_index: int | None
    playing: bool
    plan_error: str
    last_update: UpdateTiming | None


class _Clock:
    """Wall and thread CPU time at the start of an update."""

    __slots__ = ("cpu", "wall")

    def __init__(self) -> None:
        self.wall = time.perf_counter()
        self.cpu = time.thread_time()


def _number(value: float, scale: float = 1.0, digits: int = 3) -> str:
    return f"{value * scale:.{digits}f}" if math.isfinite(value) else "inf"


class _MinkowskiWorker:
    """Builds the latest pose's explicit Minkowski sum off the GUI thread (seconds, or a
    refusal), then hands the prepared model back."""

    def __init__(self, on_done) -> None:
        self._on_done = on_done
        self._wanted: SupportModel | None = None
        self._condition = threading.Condition()
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name="rung-minkowski", daemon=True)
        self._thread.start()

    def submit(self, support: SupportModel) -> None:
        with self._condition:
            self._wanted = support
            self._condition.notify()

    def stop(self) -> None:
        with self._condition:
            self._stopped = True
            self._condition.notify()
        self._thread.join(timeout=10.0)

    def _run(self) -> None:
        while True:
            with self._condition:
                while self._wanted is None and not self._stopped:
                    self._condition.wait()
                if self._stopped:
                    return
                support = self._wanted
                # wait for the pose to settle: a newer one replaces this one
                self._condition.wait(MINKOWSKI_SETTLE)
                if self._stopped:
                    return
                if self._wanted is not support:
                    continue
                self._wanted = None
            try:
                support.build_minkowski()
            except Exception:  # a bug here must not kill the viewer; the panel says "pending"
                logger.exception("building the Minkowski sum failed")
                continue
            self._on_done(support)


class ViewerApp:
    """The viewer's state and behaviour over the caller's viser server.

    Args:
        server: A ``viser.ViserServer`` created (and later stopped) by the caller.
        scene: The scene to show.
        timeline: A plan's timeline to play (None without a plan).
        plan_error: Why the given plan could not be read, shown in the page ("" if none).
        replay: The plan's replay result (predicted vs measured ratios) to list.
        replay_error: Why the replay file could not be read ("" if none).
        solver: An ``ik.StanceSolver`` for the scene (built on first use when None).
        candidates: Candidates solved per stance by default.
        solve_on_start: Solve the default stance at start (when there is no plan).
        minkowski_budget: Largest explicit Minkowski sum built [points].
        plan_name: The plan's file name, shown in the plan panel's title.
    """

    def __init__(
        self,
        server,
        scene: Scene,
        *,
        timeline: Timeline | None = None,
        plan_error: str = "",
        replay: Replay | None = None,
        replay_error: str = "",
        solver=None,
        candidates: int = 4,
        solve_on_start: bool = True,
        minkowski_budget: int = MINKOWSKI_BUDGET,
        plan_name: str = "",
    ) -> None:
        self.server = server
        self.scene = scene
        self.timeline = timeline
        self.plan_error = plan_error
        self.minkowski_budget = minkowski_budget
        self._solver = solver
        self._lock = threading.RLock()
        self._gravity = np.array([0.0, 0.0, -GRAVITY])
        self._to_scene_q = (configuration_map(timeline.plan.joint_names,
                                              scene.robot.joint_names)
                            if timeline is not None else None)
        # what is shown
        self._source = "none"
        self._label = ""
        self._metrics = ""
        self._stance: Stance | None = None
        self._q: np.ndarray | None = None
        self._mass = scene.robot.mass
        self._support: SupportModel | None = None
        self._evaluation: PoseEvaluation | None = None
        self._error = ""
        self._com: np.ndarray | None = None
        self._com_dragged = False
        self._candidates: list = []
        self._candidate_index: int | None = None
        self._waypoint_index: int | None = None
        self._timings: deque[UpdateTiming] = deque(maxlen=LATENCY_WINDOW)
        self._playing = False
        self._play_thread: threading.Thread | None = None
        self._play_generation = 0
        self._pending: dict[str, object] = {}
        self._pending_lock = threading.Lock()
        self._draining = False

        server.gui.configure_theme(control_width="large")
        server.gui.add_markdown(f"**rung viewer**: scene `{scene.name}`")
        self.scene_view = SceneView(server, scene)
        self.contact_view = ContactView(server, force_scale=FORCE_SCALE)
        self.robot_view = RobotView(self.scene_view, on_com_drag=self._request_com)
        self.verdict_panel = VerdictPanel(server, force_scale=FORCE_SCALE)
        self.plan_panel = None
        if timeline is not None or plan_error:
            self.plan_panel = PlanPanel(
                server, timeline, error=plan_error, replay=replay, replay_error=replay_error,
                on_step=self._request_waypoint, on_play=self.play,
                title=f"Plan {plan_name}" if plan_name else "Plan",
            )
        self.candidate_panel = CandidatePanel(
            server, scene, on_solve=self._solve_from_gui, on_select=self._request_candidate)
        self.pose_panel = PosePanel(
            server, scene, on_joint=self._request_joint, on_reset_com=self.reset_com,
            on_visible=self.robot_view.set_visible,
            on_opacity=self.scene_view.set_robot_opacity, opacity=ROBOT_OPACITY)
        self.scene_view.set_robot_opacity(ROBOT_OPACITY)
        self._minkowski = _MinkowskiWorker(self._minkowski_done)
        if timeline is not None:
            self.select_waypoint(0)
        elif solve_on_start:
            self.solve(default_stance(scene), candidates)
        if plan_error:
            self.verdict_panel.source.content = f"**plan error**: {plan_error}"

    # -- lifecycle -----------------------------------------------------------------------------

    def close(self) -> None:
        """Stop playback and the background worker (the caller stops its server)."""
        self.play(False)
        self._minkowski.stop()

    # -- snapshot ------------------------------------------------------------------------------

    def state(self) -> ViewState:
        with self._lock:
            evaluation = self._evaluation
            verdicts = ({} if evaluation is None
                        else {m: v.text for m, v in evaluation.verdicts.items()})
            lp = None if evaluation is None else evaluation.lp.strength_ratio
            return ViewState(
                source=self._source,
                label=self._label,
                stance="" if self._stance is None else str(self._stance),
                q=None if self._q is None else self._q.copy(),
                com=None if self._com is None else self._com.copy(),
                com_dragged=self._com_dragged,
                verdicts=verdicts,
                lp_ratio=lp,
                com_in_region=bool(evaluation is not None and evaluation.com_in_region),
                candidate_index=self._candidate_index,
                candidate_count=len(self._candidates),
                waypoint_index=self._waypoint_index,
                playing=self._playing,
                plan_error=self.plan_error,
                last_update=self._timings[-1] if self._timings else None,
            )

    @property
    def timings(self) -> list[UpdateTiming]:
        with self._lock:
            return list(self._timings)

    @property
    def candidates(self) -> list:
        with self._lock:
            return list(self._candidates)

    # -- showing a pose ------------------------------------------------------------------------

    def _show(self, kind: str, start: _Clock, *, q: np.ndarray, stance: Stance, contacts,
              effector_limits, mass: float, source: str, label: str, metrics: str) -> None:
        """Show a new pose with its own contacts: prepare its support and evaluate its CoM."""
        self._source, self._label, self._metrics = source, label, metrics
        self._q = np.array(q, dtype=float)
        self._stance = stance
        self._mass = float(mass)
        self._com = self.scene.center_of_mass(self._q)
        self._com_dragged = False
        self._support = None
        self._error = ""
        if contacts:
            try:
                self._support = SupportModel(contacts, mass, effector_limits,
                                             gravity=self._gravity,
                                             minkowski_budget=self.minkowski_budget)
            except StabilityError as error:  # shown in the page; the pose is still drawn
                self._error = f"these contacts cannot be evaluated: {error}"
        else:
            self._error = f"no contacts: the pose touches none of its holds ({stance})"
        self.robot_view.show(self._q)
        self.robot_view.place_handle(self._com)
        self.pose_panel.show_configuration(self._q)
        self._redraw(kind, start)
        if self._support is not None:
            self._minkowski.submit(self._support)

    def _redraw(self, kind: str, start: _Clock) -> None:
        """Evaluate the current support at the current CoM and draw everything that depends
        on it; record the update's timing."""
        evaluation = None
        if self._support is not None:
            evaluation = self._support.evaluate(self._com)
        self._evaluation = evaluation
        self.contact_view.show(evaluation, com=self._com)
        heading = f"**{self._label}**" + (" (CoM dragged)" if self._com_dragged else "")
        self.verdict_panel.show(heading, evaluation, metrics=self._metrics, error=self._error)
        timing = UpdateTiming(kind, time.perf_counter() - start.wall,
                              0.0 if evaluation is None else evaluation.compute_time,
                              time.thread_time() - start.cpu)
        self._timings.append(timing)
        self.verdict_panel.show_latency(timing, list(self._timings))

    def _minkowski_done(self, support: SupportModel) -> None:
        with self._lock:
            if support is self._support and self._com is not None:
                self._redraw("minkowski", _Clock())

    # -- candidates ----------------------------------------------------------------------------

    def _solve_from_gui(self, text: str, count: int) -> None:
        if not text:
            self.candidate_panel.show_solving("choose at least one hold")
            return
        try:
            stance = self.scene.parse_stance(text)
        except ValueError as error:
            self.candidate_panel.show_solving(f"**bad stance**: {error}")
            return
        self.solve(stance, count)

    def solve(self, stance: Stance | str, count: int = 4) -> list:
        """Solve ``count`` IK candidates for ``stance`` and show the best."""
        with self._lock:
            if isinstance(stance, str):
                stance = self.scene.parse_stance(stance)
            self.play(False)
            self.candidate_panel.show_stance(stance)
            self.candidate_panel.show_solving(f"solving {count} candidates for {stance} ...")
            start = time.perf_counter()
            if self._solver is None:
                from ik import StanceSolver

                self._solver = StanceSolver(self.scene)
            self._candidates = list(self._solver.candidates(stance, int(count)))
            elapsed = time.perf_counter() - start
            accepted = sum(1 for s in self._candidates if s.success)
            self.candidate_panel.show_candidates(
                self._candidates, 0,
                f"{stance}: {accepted} of {len(self._candidates)} accepted, solved in "
                f"{elapsed:.1f} s",
            )
            self.select_candidate(0)
            return list(self._candidates)

    def select_candidate(self, index: int) -> None:
        """Show candidate ``index`` (0-based, best first) with its metrics."""
        with self._lock:
            start = _Clock()
            if not 0 <= index < len(self._candidates):
                raise IndexError(f"candidate {index} out of range 0..{len(self._candidates) - 1}")
            self._candidate_index = index
            self._waypoint_index = None
            solution = self._candidates[index]
            position = max((e.position for e in solution.limb_errors), default=0.0)
            verdict = "accepted" if solution.success else f"rejected: {solution.reason}"
            metrics = (
                f"IK: {verdict}  \nlp strength ratio {_number(solution.strength_ratio)}, "
                f"clearance {_number(solution.clearance, 1e3, 1)} mm, pad error "
                f"{position * 1e3:.2f} mm, joint-limit margin "
                f"{_number(solution.joint_limit_margin)} rad, score {solution.score:.3f}"
            )
            self._show(
                "candidate", start, q=solution.q, stance=solution.stance,
                contacts=solution.contacts, effector_limits=solution.effector_limits,
                mass=solution.mass, source="candidate",
                label=f"candidate {index + 1} of {len(self._candidates)}: {solution.stance}",
                metrics=metrics,
            )
            self.candidate_panel.show_candidates(self._candidates, index,
                                                 self.candidate_panel.status.content)

    # -- plan ----------------------------------------------------------------------------------

    def select_waypoint(self, index: int) -> None:
        """Show the plan's waypoint ``index`` (0-based, in time order)."""
        with self._lock:
            if self.timeline is None:
                raise IndexError("there is no plan to step through")
            start = _Clock()
            if not 0 <= index < len(self.timeline):
                raise IndexError(f"waypoint {index} out of range 0..{len(self.timeline) - 1}")
            self._waypoint_index = index
            self._candidate_index = None
            waypoint = self.timeline.waypoint(index)
            segment = self.timeline.segment(index)
            stance = self.scene.parse_stance(segment.support.to_text())
            metrics = (
                f"plan: lp strength ratio {_number(waypoint.strength_ratio)}, clearance "
                f"{waypoint.clearance * 1e3:.1f} mm, {len(waypoint.contacts)} contacts "
                f"(the verdicts above are recomputed from them)"
            )
            self._show(
                "waypoint", start, q=self._to_scene_q(waypoint.q), stance=stance,
                contacts=waypoint.contacts, effector_limits=segment.effector_limits,
                mass=self.timeline.plan.mass, source="waypoint",
                label=self.timeline.label(index), metrics=metrics,
            )
            if self.plan_panel is not None:
                self.plan_panel.show_index(index)

    def play(self, playing: bool = True) -> None:
        """Play the plan from the shown waypoint at the panel's speed, or pause it."""
        with self._lock:
            if self.timeline is None or playing == self._playing:
                return
            self._playing = playing
            if self.plan_panel is not None:
                self.plan_panel.show_playing(playing)
            if playing:
                if self._waypoint_index is None or self._waypoint_index >= len(self.timeline) - 1:
                    self.select_waypoint(0)
                # A paused loop sees the flag at its next frame and ends by itself (no join:
                # the caller may hold the lock the loop waits for).
                self._play_generation += 1
                self._play_thread = threading.Thread(
                    target=self._play_loop, args=(self._play_generation,), name="rung-play",
                    daemon=True)
                self._play_thread.start()

    def _play_loop(self, generation: int) -> None:
        with self._lock:
            t = self.timeline.entries[self._waypoint_index or 0].t
        last = time.perf_counter()
        while True:
            time.sleep(PLAY_PERIOD)
            now = time.perf_counter()
            with self._lock:
                if not self._playing or generation != self._play_generation:
                    return
                speed = self.plan_panel.speed_factor if self.plan_panel is not None else 1.0
                t += (now - last) * speed
                last = now
                index = self.timeline.index_at(t)
                if index != self._waypoint_index:
                    self.select_waypoint(index)
                if index >= len(self.timeline) - 1:
                    self._playing = False
                    if self.plan_panel is not None:
                        self.plan_panel.show_playing(False)
                    return

    # -- live edits ----------------------------------------------------------------------------

    def drag_com(self, com) -> PoseEvaluation | None:
        """Evaluate the shown pose's contacts with the CoM at ``com`` (shape (3,) [m])."""
        with self._lock:
            start = _Clock()
            if self._q is None:
                return None
            self._com = np.array(com, dtype=float).reshape(3)
            self._com_dragged = True
            self._redraw("com", start)
            return self._evaluation

    def reset_com(self) -> None:
        """Put the CoM back at the pose's own CoM."""
        with self._lock:
            if self._q is None:
                return
            start = _Clock()
            self._com = self.scene.center_of_mass(self._q)
            self._com_dragged = False
            self.robot_view.place_handle(self._com)
            self._redraw("com", start)

    def set_joint(self, name: str, value: float) -> PoseEvaluation | None:
        """Move one joint of the shown pose to ``value`` [rad or m]: the contacts are
        re-extracted from the scene for the pose's stance, and every verdict follows."""
        with self._lock:
            start = _Clock()
            if self._q is None or self._stance is None:
                return None
            q = self._q.copy()
            q[self.scene.robot.joint_q_index(name)] = float(value)
            stance = self._stance
            try:
                contacts = self.scene.contacts(q, stance)
                error = ""
            except ContactExtractionError as failure:  # a holding limb left its hold
                contacts, error = [], str(failure)
            nearest = self.scene.collisions(q, stance=stance, margin=CLEARANCE_PROBE)
            clearance = min((c.distance for c in nearest), default=CLEARANCE_PROBE)
            base = self._label.split(" (edited")[0]
            metrics = (f"edited: {name} = {value:.3f}; clearance {clearance * 1e3:.1f} mm "
                       f"(capped at {CLEARANCE_PROBE * 1e3:.0f}), {len(contacts)} contacts")
            self._show(
                "joint", start, q=q, stance=stance, contacts=contacts,
                effector_limits=self.scene.effector_limits(stance), mass=self.scene.robot.mass,
                source="edited", label=f"{base} (edited)", metrics=metrics,
            )
            if error:
                self._error = error
                self.verdict_panel.show(f"**{self._label}**", None, metrics=metrics,
                                        error=error)
            return self._evaluation

    # -- GUI requests, coalesced -----------------------------------------------------------------

    def _request(self, kind: str, value) -> None:
        """Apply the latest value of each kind of request; requests that arrive while one is
        being applied replace each other, so a dragged slider never builds a backlog."""
        with self._pending_lock:
            self._pending[kind] = value
            if self._draining:
                return
            self._draining = True
        while True:
            with self._pending_lock:
                if not self._pending:
                    self._draining = False
                    return
                kind, value = next(iter(self._pending.items()))
                del self._pending[kind]
            try:
                if kind == "com":
                    self.drag_com(value)
                elif kind == "joint":
                    self.set_joint(*value)
                elif kind == "candidate":
                    self.select_candidate(value)
                elif kind == "waypoint":
                    self.play(False) if self._playing and value != self._waypoint_index else None
                    self.select_waypoint(value)
            except Exception:
                logger.exception("viewer update %s failed", kind)

    def _request_com(self, com: np.ndarray) -> None:
        self._request("com", com)

    def _request_joint(self, name: str, value: float) -> None:
        self._request("joint", (name, value))

    def _request_candidate(self, index: int) -> None:
        self._request("candidate", index)

    def _request_waypoint(self, index: int) -> None:
        self._request("waypoint", index)
