"""Scene configuration: frozen dataclasses read from TOML, with ``--set key.path=value`` overrides.

World layout: z up, the ground at z = 0, the robot starts near the origin facing +x; the ladder's
rungs run along y at x = ``ladder.distance``; the safety cage is on the climber's side (x below
the rungs) and the wall behind the ladder (x above). Rungs are numbered from 1 (the lowest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from scenes.errors import SceneConfigError
from scenes.validation import finite, from_table, read_toml, require
from stability.validation import MAX_FRICTION

#: Preset name -> shipped scene file.
PRESETS_DIR = Path(__file__).parent / "presets"
DEFAULT_PRESET = "ladder_caged"


def _within(key: str, value, low: float, high: float, unit: str, why: str, *, open_low=True):
    """Require ``low < value <= high`` (``low <= value`` unless ``open_low``) [``unit``];
    ``why`` says where the bound comes from (printed with a bad value)."""
    inside = finite(value) and (low < value if open_low else low <= value) and value <= high
    bracket = "(" if open_low else "["
    require(inside, key, value, f"a number in {bracket}{low:g}, {high:g}] [{unit}]: {why}")


def _count(key: str, value: int, low: int, high: int, why: str) -> None:
    require(low <= value <= high, key, value, f"an integer in [{low}, {high}]: {why}")


#: The size bounds below bound every scene by what a ladder can be, so no value makes a scene
#: that is absurd or slow to build. Fixed-ladder rules (US fixed-ladder rules; ISO 14122-4):
#: rungs 0.25-0.36 m apart (ISO pitch 0.225-0.30 m), clear width >= 0.41 m (ISO 0.40-0.60 m),
#: rungs >= 19 mm thick; cage 0.686-0.762 m from the rung axes to its back, >= 0.686 m wide,
#: hoops <= 1.22 m apart, starting 2.1-2.4 m above the access level.
STANDARD = "fixed-ladder rules"
#: Tallest ladder [m along the rails]: a fixed ladder's flight without a landing is at most
#: about 15 m (cages) and the longest in use about 30 m.
MAX_LADDER_LENGTH = 30.0
#: Most ladder and cage parts (rungs, rails, hoop segments and straps, bars): a 30 m caged
#: ladder at standard spacings has about 550, and checking every cage part against every
#: rung takes seconds at 1000 (18 s at 1600).
MAX_LADDER_PARTS = 1000


@dataclass(frozen=True)
class RobotConfig:
    """Attributes: file: built-in robot name or robot file path (relative to the scene file);
    start_xy: base start position on the ground [m]; start_yaw: base heading [deg]."""

    file: str = "humanoid"
    start_xy: tuple[float, float] = (0.0, 0.0)
    start_yaw: float = 0.0

    def __post_init__(self) -> None:
        require(bool(self.file), "file", self.file, "a robot name or robot file path")
        require(all(finite(v) and abs(v) <= 100.0 for v in self.start_xy), "start_xy",
                list(self.start_xy), "two numbers within +-100 [m] (on the ground slab)")
        require(finite(self.start_yaw), "start_yaw", self.start_yaw, "a finite angle [deg]")


@dataclass(frozen=True)
class GroundConfig:
    """A square slab whose top face is z = 0. Attributes: size (side) [m], thickness [m]."""

    enabled: bool = True
    size: float = 8.0
    thickness: float = 0.1

    def __post_init__(self) -> None:
        _within("size", self.size, 0.0, 100.0, "m", "a slab for a robot and a ladder")
        _within("thickness", self.thickness, 0.0, 10.0, "m", "a slab, not a tower")


@dataclass(frozen=True)
class LadderConfig:
    """A fixed ladder: rungs (cylinders along y) between two rails.

    Attributes:
        distance: Horizontal distance from the origin to the rung axes at the ground [m].
        rung_count: Number of rungs (>= 1).
        rung_spacing: Distance between consecutive rung axes along the rails [m].
        first_rung_height: Height of rung 1's axis above the ground, along the rails [m].
        rung_diameter: [m].
        width: Clear width between the rails [m].
        rail_width: Rail thickness along y [m].
        rail_depth: Rail depth along x [m].
        rail_extension: Rails continue this far above the top rung [m].
        incline: Tilt of the rails from vertical, the top leaning away from the robot [deg].
    """

    enabled: bool = True
    distance: float = 0.45
    rung_count: int = 12
    rung_spacing: float = 0.30
    first_rung_height: float = 0.30
    rung_diameter: float = 0.04
    width: float = 0.60
    rail_width: float = 0.02
    rail_depth: float = 0.06
    rail_extension: float = 0.9
    incline: float = 0.0

    def __post_init__(self) -> None:
        _within("distance", self.distance, 0.0, 5.0, "m", "the robot starts near the ladder")
        _count("rung_count", self.rung_count, 1, 100,
               f"a ladder at most {MAX_LADDER_LENGTH:g} m long")
        _within("rung_spacing", self.rung_spacing, 0.15, 0.6, "m",
                f"{STANDARD} space rungs 0.225-0.36 m apart")
        _within("first_rung_height", self.first_rung_height, 0.0, 1.0, "m",
                f"{STANDARD} put rung 1 about one rung spacing above the ground")
        _within("rung_diameter", self.rung_diameter, 0.01, 0.1, "m",
                f"{STANDARD} ask >= 19 mm; hands grasp rungs of 19-50 mm")
        require(
            self.first_rung_height > 0.5 * self.rung_diameter,
            "first_rung_height",
            self.first_rung_height,
            f"more than half ladder.rung_diameter ({0.5 * self.rung_diameter} m), above ground",
        )
        _within("width", self.width, 0.3, 1.2, "m",
                f"{STANDARD} ask a clear width of 0.40-0.60 m")
        _within("rail_width", self.rail_width, 0.0, 0.2, "m", "a rail, not a wall")
        _within("rail_depth", self.rail_depth, 0.0, 0.3, "m", "a rail, not a wall")
        require(
            self.rail_depth >= self.rung_diameter,
            "rail_depth",
            self.rail_depth,
            f"at least ladder.rung_diameter ({self.rung_diameter} m) so rungs end in the rails",
        )
        _within("rail_extension", self.rail_extension, 0.0, 3.0, "m",
                f"{STANDARD} extend rails about 1.07 m above the landing", open_low=False)
        require(
            self.rail_length <= MAX_LADDER_LENGTH,
            "rung_count",
            self.rung_count,
            f"a ladder at most {MAX_LADDER_LENGTH:g} m long along its rails (these rungs make "
            f"it {self.rail_length:.2f} m with ladder.first_rung_height and "
            f"ladder.rail_extension)",
        )
        require(finite(self.incline) and 0.0 <= self.incline < 75.0, "incline", self.incline,
                "an angle in [0, 75) [deg] from vertical")

    @property
    def top_rung_height(self) -> float:
        """Distance along the rails from the ground to the top rung's axis [m]."""
        return self.first_rung_height + (self.rung_count - 1) * self.rung_spacing

    @property
    def rail_length(self) -> float:
        return self.top_rung_height + self.rail_extension


@dataclass(frozen=True)
class CageConfig:
    """A safety cage on the climber's side of the ladder.

    Each hoop is a half circle of radius ``width / 2`` whose back is ``clearance`` behind the
    rung axes, joined to the rails by straight straps; vertical bars run along the half circle.

    Attributes:
        start_height: Height of the lowest hoop above the ground, along the rails [m].
        clearance: Distance from the rung axes to the back of the cage [m].
        width: Inside width of the cage (the hoop diameter) [m].
        hoop_spacing: Distance between hoops along the rails [m].
        bar_count: Number of vertical bars (>= 2), spread evenly over the half circle.
        bar_size: Side of the square cross-section of the hoops and bars [m].
        hoop_segments: Straight segments approximating each half circle (>= 2).
    """

    enabled: bool = True
    start_height: float = 2.2
    clearance: float = 0.72
    width: float = 0.72
    hoop_spacing: float = 0.9
    bar_count: int = 7
    bar_size: float = 0.025
    hoop_segments: int = 12

    def __post_init__(self) -> None:
        _within("start_height", self.start_height, 0.0, 10.0, "m",
                f"{STANDARD} start the cage 2.1-2.4 m above the access level")
        _within("clearance", self.clearance, 0.3, 1.5, "m",
                f"{STANDARD} put the cage's back 0.686-0.762 m from the rung axes")
        _within("width", self.width, 0.2, 1.5, "m", f"{STANDARD} ask >= 0.686 m")
        _within("hoop_spacing", self.hoop_spacing, 0.2, 1.5, "m",
                f"{STANDARD} space hoops at most 1.22 m apart")
        _count("bar_count", self.bar_count, 2, 32,
               f"{STANDARD} space bars at most 0.24 m apart, 5-7 on a cage")
        _within("bar_size", self.bar_size, 0.0, 0.1, "m", "a bar, not a wall")
        _count("hoop_segments", self.hoop_segments, 2, 64,
               "12 straight segments already follow the half circle within 10 mm")
        require(
            self.clearance > 0.5 * self.width + self.bar_size,
            "clearance",
            self.clearance,
            f"more than half cage.width plus cage.bar_size ({0.5 * self.width + self.bar_size} m):"
            " the hoop must stay behind the rungs",
        )


@dataclass(frozen=True)
class WallConfig:
    """A wall behind the ladder. Attributes: clearance from the rung axes to the wall face [m],
    thickness [m], width [m]; its height follows the rails."""

    enabled: bool = True
    clearance: float = 0.18
    thickness: float = 0.2
    width: float = 3.0

    def __post_init__(self) -> None:
        _within("clearance", self.clearance, 0.0, 3.0, "m",
                "about 0.18 m behind the rungs on fixed ladders")
        _within("thickness", self.thickness, 0.0, 2.0, "m", "a wall")
        _within("width", self.width, 0.0, 20.0, "m", "a wall behind one ladder")


@dataclass(frozen=True)
class FrictionConfig:
    """Coulomb friction coefficients [-] (default 0.4, as in the paper's code)."""

    rungs: float = 0.4
    ground: float = 0.4

    def __post_init__(self) -> None:
        for key in ("rungs", "ground"):
            _within(key, getattr(self, key), 0.0, MAX_FRICTION, "-",
                    "dry friction coefficients stay below about 2", open_low=False)


@dataclass(frozen=True)
class LimitsConfig:
    """Force limits.

    Attributes:
        foot_weight_factor: Cap on each foot's total normal force, in robot weights m g [-]
            (2 in the paper's code).
        palm_weight_factor: Cap on each palm contact point, in m g [-] (0.5 in the paper's code).
        hand_max_force: Cap on each hand's total normal force [N]; unset: the finger model
            n_f tau_f / L_f of the robot file (Eq 7).
    """

    foot_weight_factor: float = 2.0
    palm_weight_factor: float = 0.5
    hand_max_force: float | None = None

    def __post_init__(self) -> None:
        for key in ("foot_weight_factor", "palm_weight_factor"):
            _within(key, getattr(self, key), 0.0, 1000.0, "-",
                    "a cap of 1000 robot weights is unlimited already")
        if self.hand_max_force is not None:
            _within("hand_max_force", self.hand_max_force, 0.0, 1e9, "N",
                    "1e9 N is unlimited for any robot")


@dataclass(frozen=True)
class ContactsConfig:
    """Contact extraction. Attributes: tolerance: largest gap between a limb's point and its
    hold's surface that still counts as touching [m]."""

    tolerance: float = 0.01

    def __post_init__(self) -> None:
        _within("tolerance", self.tolerance, 0.0, 0.1, "m",
                "a gap wider than 10 cm is not a touch")


@dataclass(frozen=True)
class SceneConfig:
    """A whole scene file. ``name`` defaults to the file's stem."""

    name: str = ""
    description: str = ""
    robot: RobotConfig = field(default_factory=RobotConfig)
    ground: GroundConfig = field(default_factory=GroundConfig)
    ladder: LadderConfig = field(default_factory=LadderConfig)
    cage: CageConfig = field(default_factory=CageConfig)
    wall: WallConfig = field(default_factory=WallConfig)
    friction: FrictionConfig = field(default_factory=FrictionConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    contacts: ContactsConfig = field(default_factory=ContactsConfig)

    def __post_init__(self) -> None:
        ladder, cage = self.ladder, self.cage
        if ladder.enabled:
            parts = self.ladder_parts
            require(
                parts <= MAX_LADDER_PARTS,
                "cage.hoop_spacing" if cage.enabled else "ladder.rung_count",
                cage.hoop_spacing if cage.enabled else ladder.rung_count,
                f"a ladder and cage of at most {MAX_LADDER_PARTS} parts (these sizes make "
                f"{parts}: fewer rungs, fewer hoop segments or hoops farther apart)",
            )
        if ladder.enabled and cage.enabled:
            require(
                cage.start_height < ladder.rail_length,
                "cage.start_height",
                cage.start_height,
                f"below the top of the rails ({ladder.rail_length:.3f} m along the rails)",
            )
        require(
            not (cage.enabled and not ladder.enabled),
            "cage.enabled",
            cage.enabled,
            "false when ladder.enabled is false (a cage needs a ladder)",
        )
        require(
            not (self.wall.enabled and not ladder.enabled),
            "wall.enabled",
            self.wall.enabled,
            "false when ladder.enabled is false (the wall stands behind the ladder)",
        )
        if ladder.enabled and self.wall.enabled:
            require(
                self.wall.clearance > 0.5 * ladder.rail_depth,
                "wall.clearance",
                self.wall.clearance,
                f"more than half ladder.rail_depth ({0.5 * ladder.rail_depth} m)",
            )


    @property
    def ladder_parts(self) -> int:
        """Rungs, rails, hoop segments and straps, and bars the world will hold (0 without a
        ladder): what building and collision-checking the scene costs."""
        ladder, cage = self.ladder, self.cage
        if not ladder.enabled:
            return 0
        parts = ladder.rung_count + 2
        if cage.enabled:
            span = ladder.rail_length - cage.start_height
            hoops = max(0, math.floor(span / cage.hoop_spacing + 1e-9) + 1)
            parts += hoops * (cage.hoop_segments + 2) + cage.bar_count
        return parts


def parse_override(text: str) -> tuple[str, object]:
    """Split ``key.path=value``; the value is read as TOML (a bare word is a string).

    Raises:
        SceneConfigError: without ``=`` or with an empty key.
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise SceneConfigError(
            f"--set {text!r}: expected KEY.PATH=VALUE, e.g. ladder.rung_spacing=0.33"
        )
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    except RecursionError as error:
        raise SceneConfigError(
            f"--set {key}: the value nests arrays or tables too deeply to read"
        ) from error
    return key, value


def apply_overrides(table: dict, overrides) -> dict:
    """A copy of the raw scene table with ``(key.path, value)`` overrides applied."""
    import copy

    result = copy.deepcopy(table)
    for key, value in overrides:
        parts = key.split(".")
        node = result
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise SceneConfigError(
                    f"--set {key}: {'.'.join(parts[: depth + 1])} is a value, not a table"
                )
            node = child
        node[parts[-1]] = value
    return result


def resolve_scene_file(name_or_path: str | Path) -> Path:
    """The file of a preset name (``ladder_caged``) or a path."""
    text = str(name_or_path)
    preset = PRESETS_DIR / f"{text}.toml"
    if "/" not in text and not text.endswith(".toml") and preset.is_file():
        return preset
    path = Path(text)
    if not path.is_file():
        names = ", ".join(preset_names())
        raise SceneConfigError(f"scene {text!r} is neither a file nor a preset ({names})")
    return path


def preset_names() -> list[str]:
    """Names of the shipped scene presets."""
    return sorted(path.stem for path in PRESETS_DIR.glob("*.toml"))


def load_scene_config(
    name_or_path: str | Path = DEFAULT_PRESET, overrides=()
) -> tuple[SceneConfig, Path]:
    """Read, override and validate a scene file.

    Args:
        name_or_path: A preset name or a scene file path.
        overrides: ``(key.path, value)`` pairs or ``key.path=value`` strings (``--set``).

    Returns:
        The config and the resolved file path (robot file paths are relative to its folder).
    """
    path = resolve_scene_file(name_or_path)
    table = read_toml(path, SceneConfigError)
    pairs = [parse_override(o) if isinstance(o, str) else tuple(o) for o in overrides]
    source = str(path)
    if pairs:
        source = f"{path} (with --set {', '.join(f'{k}={v!r}' for k, v in pairs)})"
    table = apply_overrides(table, pairs)
    table.setdefault("name", path.stem)
    config = from_table(SceneConfig, table, source=source, error_class=SceneConfigError)
    return config, path
