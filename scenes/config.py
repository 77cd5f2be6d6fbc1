"""Scene configuration: frozen dataclasses read from TOML, with ``--set key.path=value`` overrides.

World layout: z up, the ground at z = 0, the robot starts near the origin facing +x; the ladder's
rungs run along y at x = ``ladder.distance``; the safety cage is on the climber's side (x below
the rungs) and the wall behind the ladder (x above). Rungs are numbered from 1 (the lowest).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from scenes.errors import SceneConfigError
from scenes.validation import finite, from_table, read_toml, require

#: Preset name -> shipped scene file.
PRESETS_DIR = Path(__file__).parent / "presets"
DEFAULT_PRESET = "ladder_caged"


def _positive(key: str, value: float, unit: str = "m") -> None:
    require(finite(value) and value > 0, key, value, f"a number > 0 [{unit}]")


def _non_negative(key: str, value: float, unit: str = "m") -> None:
    require(finite(value) and value >= 0, key, value, f"a number >= 0 [{unit}]")


@dataclass(frozen=True)
class RobotConfig:
    """Attributes: file: built-in robot name or robot file path (relative to the scene file);
    start_xy: base start position on the ground [m]; start_yaw: base heading [deg]."""

    file: str = "humanoid"
    start_xy: tuple[float, float] = (0.0, 0.0)
    start_yaw: float = 0.0

    def __post_init__(self) -> None:
        require(bool(self.file), "file", self.file, "a robot name or robot file path")
        require(all(finite(v) for v in self.start_xy), "start_xy", list(self.start_xy),
                "two finite numbers [m]")
        require(finite(self.start_yaw), "start_yaw", self.start_yaw, "a finite angle [deg]")


@dataclass(frozen=True)
class GroundConfig:
    """A square slab whose top face is z = 0. Attributes: size (side) [m], thickness [m]."""

    enabled: bool = True
    size: float = 8.0
    thickness: float = 0.1

    def __post_init__(self) -> None:
        _positive("size", self.size)
        _positive("thickness", self.thickness)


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
        _positive("distance", self.distance)
        require(self.rung_count >= 1, "rung_count", self.rung_count, "an integer >= 1")
        _positive("rung_spacing", self.rung_spacing)
        _positive("first_rung_height", self.first_rung_height)
        _positive("rung_diameter", self.rung_diameter)
        require(
            self.rung_diameter < self.rung_spacing,
            "rung_diameter",
            self.rung_diameter,
            f"less than ladder.rung_spacing ({self.rung_spacing} m) so rungs do not overlap",
        )
        require(
            self.first_rung_height > 0.5 * self.rung_diameter,
            "first_rung_height",
            self.first_rung_height,
            f"more than half ladder.rung_diameter ({0.5 * self.rung_diameter} m), above ground",
        )
        _positive("width", self.width)
        _positive("rail_width", self.rail_width)
        _positive("rail_depth", self.rail_depth)
        require(
            self.rail_depth >= self.rung_diameter,
            "rail_depth",
            self.rail_depth,
            f"at least ladder.rung_diameter ({self.rung_diameter} m) so rungs end in the rails",
        )
        _non_negative("rail_extension", self.rail_extension)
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
        _positive("start_height", self.start_height)
        _positive("clearance", self.clearance)
        _positive("width", self.width)
        _positive("hoop_spacing", self.hoop_spacing)
        require(self.bar_count >= 2, "bar_count", self.bar_count, "an integer >= 2")
        _positive("bar_size", self.bar_size)
        require(self.hoop_segments >= 2, "hoop_segments", self.hoop_segments, "an integer >= 2")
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
        _positive("clearance", self.clearance)
        _positive("thickness", self.thickness)
        _positive("width", self.width)


@dataclass(frozen=True)
class FrictionConfig:
    """Coulomb friction coefficients [-] (default 0.4, as in the paper's code)."""

    rungs: float = 0.4
    ground: float = 0.4

    def __post_init__(self) -> None:
        _non_negative("rungs", self.rungs, "-")
        _non_negative("ground", self.ground, "-")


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
        _positive("foot_weight_factor", self.foot_weight_factor, "-")
        _positive("palm_weight_factor", self.palm_weight_factor, "-")
        if self.hand_max_force is not None:
            _positive("hand_max_force", self.hand_max_force, "N")


@dataclass(frozen=True)
class ContactsConfig:
    """Contact extraction. Attributes: tolerance: largest gap between a limb's point and its
    hold's surface that still counts as touching [m]."""

    tolerance: float = 0.01

    def __post_init__(self) -> None:
        _positive("tolerance", self.tolerance)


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
