"""Stances: which limb rests on which hold (a rung, the ground) or on nothing."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from scenes.errors import StanceError
from scenes.robot_file import LIMBS
from stability.validation import real, require

GROUND_WORDS = ("ground", "floor")
FREE_WORDS = ("none", "free", "-")


@dataclass(frozen=True)
class OnRung:
    """A limb on rung ``index`` (1 = lowest), shifted ``along`` [m] from the limb's own place
    on the rung (its slot: the IK puts hands and feet symmetrically about the rung's centre)
    along the rung's axis (+y for an untilted ladder: positive is to the robot's left)."""

    index: int
    along: float = 0.0

    def __post_init__(self) -> None:
        require(not isinstance(self.index, bool) and isinstance(self.index, int)
                and self.index >= 1, "OnRung.index", self.index, "an integer >= 1",
                error=StanceError)
        real("OnRung.along", self.along, error=StanceError)

    def __str__(self) -> str:
        return f"{self.index}" if self.along == 0.0 else f"{self.index}@{self.along:g}"


@dataclass(frozen=True)
class OnGround:
    """A limb on the ground."""

    def __str__(self) -> str:
        return "ground"


Hold = OnRung | OnGround


@dataclass(frozen=True)
class Stance:
    """Limb -> hold (``None``: the limb is free). Hashable, so it can key caches."""

    left_hand: Hold | None = None
    right_hand: Hold | None = None
    left_foot: Hold | None = None
    right_foot: Hold | None = None

    def __post_init__(self) -> None:
        for limb in LIMBS:
            value = getattr(self, limb)
            if value is not None and not isinstance(value, (OnRung, OnGround)):
                raise StanceError.for_field(f"Stance.{limb}", value,
                                            "an OnRung, an OnGround or None")

    def items(self) -> list[tuple[str, Hold]]:
        """(limb, hold) for the limbs that rest on something, in LIMBS order."""
        return [(f.name, getattr(self, f.name)) for f in fields(self) if getattr(self, f.name)]

    def hold_of(self, limb: str) -> Hold | None:
        if limb not in LIMBS:
            raise StanceError.for_field("limb", limb, f"one of {', '.join(LIMBS)}")
        return getattr(self, limb)

    def with_hold(self, limb: str, hold: Hold | None) -> Stance:
        """A copy with ``limb`` moved to ``hold``."""
        self.hold_of(limb)
        return replace(self, **{limb: hold})

    def rung_indices(self) -> list[int]:
        return [hold.index for _, hold in self.items() if isinstance(hold, OnRung)]

    def __str__(self) -> str:
        parts = [f"{limb}={hold}" for limb, hold in self.items()]
        return ",".join(parts) if parts else "none"

    @classmethod
    def parse(cls, text: str, *, rung_count: int | None = None, has_ground: bool = True) -> Stance:
        """Parse ``left_hand=6,right_hand=6@0.1,left_foot=2,right_foot=ground``.

        Each item is ``LIMB=HOLD`` with HOLD a rung number (1 = lowest), optionally ``@ALONG``,
        a shift in metres from the limb's slot along the rung, ``ground``, or ``none``. Unnamed
        limbs are free.

        Args:
            text: The stance text.
            rung_count: If given, rung numbers above it are rejected.
            has_ground: If false, ``ground`` is rejected.

        Raises:
            StanceError: for an unknown limb, a repeated limb, a malformed hold or a rung out of
                range; the message lists the valid choices.
        """
        holds: dict[str, Hold | None] = {}
        items = [item.strip() for item in text.split(",") if item.strip()]
        if not items:
            raise StanceError(f"stance {text!r} is empty: expected LIMB=HOLD[,LIMB=HOLD...]")
        for item in items:
            limb, sep, value = (part.strip() for part in item.partition("="))
            if not sep:
                raise StanceError(f"stance item {item!r}: expected LIMB=HOLD, e.g. left_hand=6")
            if limb not in LIMBS:
                raise StanceError(
                    f"stance item {item!r}: unknown limb {limb!r}; valid limbs: {', '.join(LIMBS)}"
                )
            if limb in holds:
                raise StanceError(f"stance {text!r} names {limb} twice")
            holds[limb] = _parse_hold(item, value.lower(), rung_count, has_ground)
        return cls(**holds)


def _parse_hold(item: str, value: str, rung_count: int | None, has_ground: bool) -> Hold | None:
    if value in FREE_WORDS:
        return None
    if value in GROUND_WORDS:
        if not has_ground:
            raise StanceError(f"stance item {item!r}: this scene has no ground")
        return OnGround()
    index_text, _, along_text = value.partition("@")
    try:
        index = int(index_text)
        along = float(along_text) if along_text else 0.0
    except ValueError as error:
        raise StanceError(
            f"stance item {item!r}: expected a rung number (1 = lowest) with optional @ALONG [m], "
            "'ground' or 'none'"
        ) from error
    if index < 1 or (rung_count is not None and index > rung_count):
        if rung_count == 0:
            valid = "none (this scene has no ladder)"
        else:
            valid = f"1..{rung_count}" if rung_count is not None else ">= 1"
        raise StanceError(f"stance item {item!r}: rung {index} out of range; valid rungs: {valid}")
    return OnRung(index, along)
