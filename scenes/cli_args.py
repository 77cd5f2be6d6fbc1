"""The ``--scene FILE --set key.path=value`` options shared by every command that takes a scene."""

from __future__ import annotations

import argparse

from scenes.config import DEFAULT_PRESET, preset_names


def add_scene_arguments(
    parser: argparse.ArgumentParser,
    *,
    positional: bool = False,
    default: str | None = DEFAULT_PRESET,
    default_help: str | None = None,
) -> None:
    """Add the scene option (``--scene``, or a positional ``scene`` if ``positional``) and
    the repeatable ``--set KEY=VALUE``; ``default`` None lets the command choose, described
    by ``default_help``."""
    help_text = (
        f"scene file or preset name ({', '.join(preset_names())}; default "
        f"{default_help or default})"
    )
    if positional:
        parser.add_argument("scene", nargs="?", default=default, help=help_text)
    else:
        parser.add_argument("--scene", default=default, metavar="FILE", help=help_text)
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene field, e.g. --set ladder.rung_spacing=0.33 (repeatable)",
    )


def load_scene_from_args(args: argparse.Namespace):
    """The :class:`scenes.Scene` named by the parsed ``scene`` and ``overrides`` arguments."""
    from scenes.scene import Scene

    return Scene.load(args.scene, overrides=args.overrides)
