"""The JSON stance format read by ``rung check``.

A stance file is one JSON object::

    {
      "mass": 48.0,                         # [kg]
      "com": [-0.3, 0.0, 0.9],              # [m], world frame
      "contacts": [                          # one object per point contact
        {"position": [0.0, 0.12, 0.0],       # [m]
         "normal": [0.0, 0.0, 1.0],          # force direction on the robot
         "mu": 0.4,
         "max_force": 941.8,                 # [N], cap on the normal force
         "effector": "left_foot"}
      ],
      "effector_limits": {"left_hand": 75.0},   # optional, [N] per effector
      "edges": 4,                                # optional, friction pyramid sides
      "gravity": [0.0, 0.0, -9.80665],           # optional, [m/s^2]
      "com_acceleration": [0.0, 0.0, 0.0],       # optional, [m/s^2]
      "angular_momentum_rate": [0.0, 0.0, 0.0],  # optional, [N m]
      "external_wrench": [0, 0, 0, 0, 0, 0]      # optional, [N, N m] about the CoM
    }

Other top-level keys (such as the joint values a ``rung pose`` candidate carries) are ignored
with a log message, except that a key that looks like a misspelt field is an error. Every
name in ``effector_limits`` must be the effector of some contact: a misspelt name would
silently remove a cap, so it is an error with a did-you-mean suggestion.
"""

from __future__ import annotations

import difflib
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stability.contact import Contact
from stability.contact_set import ContactSet, unknown_effector
from stability.errors import InputError, StabilityInputError, UnknownEffectorError
from stability.evaluate import evaluate
from stability.json_file import read_json
from stability.validation import point, relocated, robot_mass, vector
from stability.verdict import Verdict
from stability.wrench import DEFAULT_GRAVITY

logger = logging.getLogger(__name__)

REQUIRED = ("mass", "com", "contacts")
OPTIONAL = (
    "effector_limits",
    "edges",
    "gravity",
    "com_acceleration",
    "angular_momentum_rate",
    "external_wrench",
)
CONTACT_FIELDS = ("position", "normal", "mu", "max_force", "effector")


class StanceFileError(StabilityInputError):
    """A stance file is unreadable or malformed; the message gives the file and field path."""


@dataclass(frozen=True, eq=False)
class StanceFile:
    """A stance and load read from JSON (fields as in :func:`stability.evaluate`)."""

    path: str
    contacts: tuple[Contact, ...]
    com: np.ndarray
    mass: float
    effector_limits: dict[str, float] | None = None
    edges: int = 4
    gravity: tuple[float, float, float] = DEFAULT_GRAVITY
    com_acceleration: np.ndarray | None = None
    angular_momentum_rate: np.ndarray | None = None
    external_wrench: np.ndarray | None = None

    def __post_init__(self) -> None:
        """Validate with the checks ``evaluate`` applies, storing arrays and numbers."""
        set_ = object.__setattr__
        set_(self, "contacts", tuple(self.contacts))
        set_(self, "com", point("com", self.com))
        set_(self, "mass", robot_mass("mass", self.mass))
        set_(self, "gravity", vector("gravity", self.gravity))
        for name, size in (("com_acceleration", 3), ("angular_momentum_rate", 3),
                           ("external_wrench", 6)):
            if getattr(self, name) is not None:
                set_(self, name, vector(name, getattr(self, name), size=size))
        contact_set = ContactSet.build(self.contacts, self.effector_limits, self.edges)
        set_(self, "edges", contact_set.edges)
        if self.effector_limits is not None:
            set_(self, "effector_limits", dict(contact_set.effector_limits))

    def evaluate(self, method: str = "lp") -> Verdict:
        """Run ``method`` on this stance."""
        return evaluate(
            self.contacts,
            self.com,
            self.mass,
            method=method,
            effector_limits=self.effector_limits,
            edges=self.edges,
            gravity=self.gravity,
            com_acceleration=self.com_acceleration,
            angular_momentum_rate=self.angular_momentum_rate,
            external_wrench=self.external_wrench,
        )


def load_stance_file(path: str | Path) -> StanceFile:
    """Read and validate a stance file; raise :class:`StanceFileError` naming the field."""
    data = read_json(path, StanceFileError, "file")
    return parse_stance(data, source=str(path))


def parse_stance(data, source: str = "<stance>") -> StanceFile:
    """Validate already-decoded JSON data as a stance (see the module docstring)."""
    if not isinstance(data, dict):
        raise StanceFileError.for_field("top level", data, "a JSON object", source=source)
    known = REQUIRED + OPTIONAL
    for key in data:
        if key in known:
            continue
        close = difflib.get_close_matches(key, known, n=1, cutoff=0.8)
        if close:
            raise StanceFileError(
                f"{source}: unknown field {key!r}; did you mean {close[0]!r}?"
            )
        logger.info("%s: ignoring field %r (not part of the stance schema)", source, key)
    for key in REQUIRED:
        if key not in data:
            raise StanceFileError(f"{source}: missing required field {key!r}")
    contacts = _contacts(data["contacts"], source)
    fields = {}
    for key in ("com", "mass", "edges", "gravity", "com_acceleration", "angular_momentum_rate",
                "external_wrench"):
        if key in data:
            fields[key] = data[key]
    limits = data.get("effector_limits")
    if limits is not None and not isinstance(limits, dict):
        raise StanceFileError.for_field(
            "effector_limits", limits, "an object of effector name -> cap [N]", source=source
        )
    if limits:
        effectors = tuple(dict.fromkeys(contact.effector for contact in contacts))
        for name in limits:
            if isinstance(name, str) and name not in effectors:
                error = unknown_effector(
                    name, effectors, "remove the limit if that limb is not in contact"
                )
                raise _located(error, source) from error
    try:
        stance = StanceFile(path=source, contacts=contacts, effector_limits=limits, **fields)
    except StabilityInputError as error:
        raise _located(error, source) from error
    return stance


def _contacts(entries, source: str) -> tuple[Contact, ...]:
    if not isinstance(entries, list) or not entries:
        raise StanceFileError.for_field(
            "contacts", entries, "a non-empty list of contact objects", source=source
        )
    contacts = []
    for index, entry in enumerate(entries):
        where = f"{source}: contacts[{index}]"
        if not isinstance(entry, dict):
            raise StanceFileError.for_field(
                f"contacts[{index}]", entry, f"an object with {', '.join(CONTACT_FIELDS)}",
                source=source,
            )
        missing = [name for name in CONTACT_FIELDS if name not in entry]
        if missing:
            raise StanceFileError(f"{where} is missing {', '.join(missing)}")
        extra = [name for name in entry if name not in CONTACT_FIELDS]
        if extra:
            raise StanceFileError(
                f"{where} has unknown field(s) {', '.join(map(repr, extra))}; "
                f"expected {', '.join(CONTACT_FIELDS)}"
            )
        try:
            contacts.append(Contact(**entry))
        except StabilityInputError as error:
            if error.field is None:
                raise relocated(error, StanceFileError, where) from error
            # Contact.mu -> contacts[1].mu: the field's path in the file
            field = f"contacts[{index}].{error.field.removeprefix('Contact.')}"
            raise _located(error, source, field) from error
    return tuple(contacts)


def _located(error: InputError, source: str, field: str | None = None) -> StanceFileError:
    """``error`` as a :class:`StanceFileError` naming ``source`` (and ``field`` as the field's
    path in the file when given), keeping its field, value and expectation."""
    if isinstance(error, UnknownEffectorError):  # keep its did-you-mean wording
        return StanceFileError(f"{source}: {error}", field=error.field, value=error.value,
                               expected=error.expected, source=source)
    if field is not None:
        return StanceFileError.for_field(field, error.value, error.expected, source=source)
    return relocated(error, StanceFileError, source)
