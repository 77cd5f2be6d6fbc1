"""``rung view [plan.json]``: the web viewer for candidate poses and plans (viser)."""

from __future__ import annotations

import argparse
import signal
import socket
import sys
import threading
from pathlib import Path

from rung.cli.arguments import bounded_int
from rung.cli.scene_args import DEFAULT_SCENE, add_scene_arguments

#: Exit status for bad input (a busy port, a bad scene, a plan file that does not parse).
EXIT_BAD_INPUT = 2


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "view",
        help="show candidate poses and plans in a web viewer",
        description=(
            "Serve a viser web viewer of a scene: choose a stance limb by limb, solve IK "
            "candidates and step through them with every estimator's verdict, drag the CoM or "
            "move a joint and see the verdicts follow; with a plan file (rung.plan/1), play it "
            "on a timeline. The server binds 127.0.0.1 unless --host says otherwise and runs "
            "until interrupted (Ctrl-C). Exit status 0 after a clean stop, 2 on bad input "
            "(a busy port, a bad scene, a plan file that does not parse: its error is also "
            "shown in the page), 3 when the viewer failed."
        ),
    )
    parser.add_argument("plan", nargs="?", help="plan file (rung.plan/1) to play")
    add_scene_arguments(parser, default=None,
                        default_help="the plan's scene, else ladder_caged")
    parser.add_argument("--replay", metavar="FILE",
                        help="the plan's replay result, as `rung replay PLAN --json > FILE` "
                             "writes it: predicted vs measured strength ratios (default "
                             "PLAN_NAME.replay.json beside the plan, when it exists)")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to bind (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=bounded_int(0, 65535, reason="0 picks a free port"),
                        default=8080, help="port to serve on (default 8080; 0 picks a free one)")
    parser.add_argument("--candidates", type=bounded_int(1, 12, reason="each is one IK solve"),
                        default=4, help="IK candidates per stance, 1-12 (default 4)")
    parser.set_defaults(func=run)


def check_port(host: str, port: int) -> None:
    """Raise :class:`web.errors.PortInUseError` when ``port`` cannot be bound on ``host``
    (another server holds it), and :class:`web.errors.ViewerInputError` for a bad host or
    port."""
    from web.errors import PortInUseError, ViewerInputError

    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ViewerInputError("--port", port, "a port number 0..65535 (0: any free port)")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as error:
        raise ViewerInputError("--host", host, f"an address of this machine ({error})"
                               ) from error
    family, kind, proto, _, address = infos[0]
    probe = socket.socket(family, kind, proto)
    try:
        # Like the server itself, allow reuse of a port in TIME_WAIT; a listening socket
        # still refuses the bind.
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        probe.bind(address)
    except PermissionError as error:
        raise ViewerInputError("--port", port, f"a port this user may bind ({error.strerror})"
                               ) from error
    except OSError as error:
        if error.errno in (98, 48, 10048):  # EADDRINUSE on Linux, macOS, Windows
            raise PortInUseError(
                "--port", port,
                f"a free port: {port} is already in use on {host} (choose another with "
                "--port, or --port 0 for any free one)",
            ) from error
        raise ViewerInputError("--host", host, f"an address of this machine ({error.strerror})"
                               ) from error
    finally:
        probe.close()


def replay_file_of(plan: str) -> Path:
    """Where ``rung view`` looks for a plan's replay result when --replay is not given:
    ``NAME.replay.json`` beside ``NAME.json``."""
    path = Path(plan)
    return path.with_name(f"{path.stem}.replay.json")


def _load_plan(args: argparse.Namespace):
    """(timeline, plan, error text) for the plan argument."""
    from planner import load_plan
    from stability.errors import InputError
    from web.playback import Timeline

    if not args.plan:
        return None, None, ""
    try:
        plan = load_plan(args.plan)
        return Timeline(plan), plan, ""
    except InputError as error:
        return None, None, str(error)


def run(args: argparse.Namespace) -> int:
    from stability.errors import InputError

    try:
        check_port(args.host, args.port)
    except InputError as error:
        print(f"rung view: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.replay and not args.plan:
        print("rung view: error: --replay needs the plan file it replays", file=sys.stderr)
        return EXIT_BAD_INPUT

    from scenes import Scene
    from web.playback import configuration_map, load_replay

    timeline, plan, plan_error = _load_plan(args)
    if plan_error:
        print(f"rung view: error: {plan_error}", file=sys.stderr)
    if args.scene is not None:
        scene = Scene.load(args.scene, overrides=args.overrides)
    elif plan is not None:
        scene = Scene.load(plan.scene, overrides=list(plan.overrides) + list(args.overrides))
    else:
        scene = Scene.load(DEFAULT_SCENE, overrides=args.overrides)
    if timeline is not None:
        try:
            configuration_map(plan.joint_names, scene.robot.joint_names)
        except InputError as error:
            plan_error = f"{args.plan}: {error}"
            timeline = None
            print(f"rung view: error: {plan_error}", file=sys.stderr)
    replay, replay_error = None, ""
    replay_path = args.replay
    if replay_path is None and args.plan:
        beside = replay_file_of(args.plan)
        replay_path = str(beside) if beside.is_file() else None
    if replay_path and timeline is not None:
        try:
            replay = load_replay(replay_path, len(timeline.plan.segments))
        except InputError as error:
            replay_error = str(error)
            print(f"rung view: error: {replay_error}", file=sys.stderr)

    import viser

    from web.server import ViewerApp

    server = viser.ViserServer(host=args.host, port=args.port, verbose=False)
    app = None
    try:
        port = server.get_port()
        if args.port and port != args.port:  # taken between the check and the bind
            print(f"rung view: error: --port {args.port} is already in use on {args.host}",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
        app = ViewerApp(server, scene, timeline=timeline, plan_error=plan_error,
                        replay=replay, replay_error=replay_error, candidates=args.candidates,
                        plan_name=Path(args.plan).name if args.plan else "")
        shown = f"[{args.host}]" if ":" in args.host else args.host
        print(f"rung view: serving scene {scene.name} at http://{shown}:{port} "
              f"(bound to {args.host}; Ctrl-C stops)", flush=True)
        stop = threading.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
        while not stop.wait(0.5):
            pass
    finally:  # errors reach rung's main: bad input exits 2, anything else 3
        if app is not None:
            app.close()
        server.stop()
    print("rung view: stopped", flush=True)
    return EXIT_BAD_INPUT if (plan_error or replay_error) else 0
