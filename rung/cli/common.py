"""What the subcommands share once they run: checked output paths, the display check, quiet
imports of the heavy stack, and rich tables whose text is never read as markup.

Subcommand modules import this inside their ``run`` function (it imports stability), so that
building the parser stays fast.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import sys
from pathlib import Path
from types import ModuleType

from stability.errors import InputError


class CommandLineError(InputError):
    """An option value is invalid (an output path, ``--gui`` without a display, ...)."""


def import_quietly(module: str) -> ModuleType:
    """Import ``module`` with file descriptor 2 silenced: pybullet's C code prints its build
    time to stderr on import, noise in every command's output."""
    if module in sys.modules:
        return sys.modules[module]
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no real stderr (embedded interpreters): import as is
        return importlib.import_module(module)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
            imported = importlib.import_module(module)
            ctypes.CDLL(None).fflush(None)
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return imported


def plot_formats() -> tuple[str, ...]:
    """File suffixes matplotlib can write (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(f".{name}" for name in sorted(FigureCanvasBase.get_supported_filetypes()))


def output_file(path: str | Path, *, option: str, suffixes: tuple[str, ...] | None = None) -> Path:
    """Check an output file path before the work starts and create its missing folders.

    Args:
        path: The path given on the command line.
        option: The option's name for messages (``--out``).
        suffixes: Accepted file suffixes (lower case, with the dot); None accepts any.

    Raises:
        CommandLineError: the path is a folder, ends in a separator, has an unknown suffix,
            or a folder on it is a file or cannot be created or written.
    """
    text = str(path)
    path = Path(text)
    if text.endswith(("/", os.sep)) or path.is_dir():
        raise CommandLineError(f"{option} {text}: is a folder; give a file name inside it")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        shown = path.suffix or "no suffix"
        raise CommandLineError(
            f"{option} {text}: unknown file type ({shown}); use one of {', '.join(suffixes)}"
        )
    _make_folder(path.parent, option=option, given=text)
    return path


def output_folder(path: str | Path, *, option: str) -> Path:
    """Check an output folder before the work starts, creating it (and its parents).

    Raises:
        CommandLineError: the path or a folder on it is a file, or it cannot be created or
            written.
    """
    text = str(path)
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise CommandLineError(f"{option} {text}: is a file, not a folder")
    _make_folder(path, option=option, given=text)
    return path


def _make_folder(folder: Path, *, option: str, given: str) -> None:
    folder = folder if str(folder) else Path(".")
    for ancestor in (folder, *folder.parents):
        if ancestor.exists():
            if not ancestor.is_dir():
                raise CommandLineError(f"{option} {given}: {ancestor} is a file, not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as failure:
        raise CommandLineError(
            f"{option} {given}: cannot create the folder {folder}: {failure.strerror}"
        ) from failure
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CommandLineError(f"{option} {given}: the folder {folder} is not writable")


def require_display(option: str = "--gui") -> None:
    """Refuse ``option`` when no X display can be reached (before PyBullet tries and fails
    with "cannot connect to X server").

    Raises:
        CommandLineError: DISPLAY is unset, or names a local display without an X socket.
    """
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        return
    display = os.environ.get("DISPLAY", "")
    hint = "run on a desktop session, or under xvfb-run"
    if not display:
        raise CommandLineError(f"{option} needs a display, but DISPLAY is not set ({hint})")
    host, _, number = display.rpartition(":")
    number = number.split(".")[0]
    if host in ("", "unix") and number.isdigit():
        socket = Path(f"/tmp/.X11-unix/X{number}")
        if not socket.exists():
            raise CommandLineError(
                f"{option} needs a display, but DISPLAY={display} has no X server "
                f"({socket} does not exist; {hint})"
            )


def table(title: str, columns, *, right=()):
    """A rich table whose title and headers print as given (``time [ms]`` keeps its unit:
    rich would read ``[ms]`` as markup); ``right`` lists right-aligned columns."""
    from rich.markup import escape
    from rich.table import Table

    result = Table(title=escape(title))
    for column in columns:
        result.add_column(escape(column), justify="right" if column in right else "left")
    return result


def add_row(table, *cells) -> None:
    """Add a row of plain-text cells (never read as markup: reasons quote ``[a, b]`` ranges)."""
    from rich.text import Text

    table.add_row(*(Text(str(cell)) for cell in cells))


def force_gap_text(median, peak, limb) -> str:
    """A replay's force gap cell, median / peak [N] and the peak's limb: ``"27 / 238
    right_foot"``, or ``-`` when no force was commanded (position servos; NaN or None)."""
    if peak is None or peak != peak:  # NaN
        return "-"
    return f"{median:.0f} / {peak:.0f} {limb}"
