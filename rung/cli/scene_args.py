"""The ``--scene FILE --set key.path=value`` options of every command that takes a scene.

Adding the options imports nothing but the standard library (the preset names are read from
the scenes package's folder without importing it), so ``rung --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

#: The scene used when none is given (scenes.config.DEFAULT_PRESET; a test keeps them equal).
DEFAULT_SCENE = "ladder_caged"


def preset_names() -> list[str]:
    """Names of the shipped scene presets, found without importing ``scenes``."""
    spec = importlib.util.find_spec("scenes")
    if spec is None or not spec.submodule_search_locations:
        return []
    folder = Path(next(iter(spec.submodule_search_locations))) / "presets"
    return sorted(path.stem for path in folder.glob("*.toml"))


def add_scene_arguments(
    parser: argparse.ArgumentParser,
    *,
    positional: bool = False,
    default: str | None = DEFAULT_SCENE,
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
    from scenes import Scene

    return Scene.load(args.scene, overrides=args.overrides)
