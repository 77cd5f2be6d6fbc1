"""A validated set of contacts as arrays: the common input of every estimator."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from stability.contact import Contact
from stability.errors import StabilityInputError, UnknownEffectorError
from stability.pyramid import check_edges, edge_directions
from stability.validation import positive
from stability.wrench import edge_wrenches


@dataclass(frozen=True, eq=False)
class ContactSet:
    """Contacts of one stance, stacked into arrays.

    Attributes:
        contacts: The contacts, in input order.
        positions: Contact points, shape (n, 3) [m].
        normals: Unit normals, shape (n, 3).
        mu: Friction coefficients, shape (n,).
        max_force: Per-contact caps on the normal force, shape (n,) [N].
        effectors: Effector names in order of first appearance.
        effector_index: For each contact, the index of its effector in ``effectors``, shape (n,).
        effector_limits: Caps on each effector's summed normal force [N]; only effectors named
            here are capped. Every name must belong to a contact unless the set was built
            with ``allow_unused_limits=True`` (then limits of effectors without contacts
            are dropped).
        edges: Sides of each friction pyramid.
        reference: Moment reference point, the mean contact position, shape (3,) [m].
    """

    contacts: tuple[Contact, ...]
    positions: np.ndarray
    normals: np.ndarray
    mu: np.ndarray
    max_force: np.ndarray
    effectors: tuple[str, ...]
    effector_index: np.ndarray
    effector_limits: Mapping[str, float]
    edges: int
    reference: np.ndarray

    @classmethod
    def build(
        cls,
        contacts: Iterable[Contact],
        effector_limits: Mapping[str, float] | None = None,
        edges: int = 4,
        *,
        allow_unused_limits: bool = False,
    ) -> ContactSet:
        """Validate and stack ``contacts``; raise :class:`StabilityInputError` on bad input.

        A limit in ``effector_limits`` whose effector no contact belongs to raises
        :class:`UnknownEffectorError` (a misspelt name would silently remove a cap), unless
        ``allow_unused_limits`` is True: a planner that passes one limit table for every
        stance (a swinging limb has a limit but no contact) opts in with it.
        """
        if isinstance(contacts, Contact):
            raise StabilityInputError.for_field("contacts", contacts,
                                                "a sequence of Contact, not one")
        try:
            contacts = tuple(contacts)
        except TypeError as error:
            raise StabilityInputError.for_field("contacts", contacts,
                                                "a sequence of Contact") from error
        if not contacts:
            raise StabilityInputError.for_field("contacts", [], "at least one Contact")
        index_of: dict[str, int] = {}
        effector_index, mu, max_force = [], [], []
        for index, contact in enumerate(contacts):
            if not isinstance(contact, Contact):
                raise StabilityInputError.for_field(f"contacts[{index}]", contact,
                                                    "a stability.Contact")
            effector_index.append(index_of.setdefault(contact.effector, len(index_of)))
            mu.append(contact.mu)
            max_force.append(contact.max_force)
        edges = check_edges(edges)
        effectors = tuple(index_of)
        limits = _check_effector_limits(effector_limits, effectors, allow_unused_limits)
        # Contacts are validated on construction: stack them without copying per field.
        n = len(contacts)
        positions = np.concatenate([c.position for c in contacts]).reshape(n, 3)
        normals = np.concatenate([c.normal for c in contacts]).reshape(n, 3)
        friction_and_caps = np.array([mu, max_force])  # one conversion for both rows
        mu, max_force = friction_and_caps
        effector_index = np.array(effector_index)
        reference = np.add.reduce(positions, axis=0) / n  # the mean, without its wrapper
        for array in (positions, normals, mu, max_force, effector_index, reference):
            array.setflags(write=False)
        return cls(contacts=contacts, positions=positions, normals=normals, mu=mu,
                   max_force=max_force, effectors=effectors, effector_index=effector_index,
                   effector_limits=limits, edges=edges, reference=reference)

    def __len__(self) -> int:
        return len(self.contacts)

    def single_contact_limits(self) -> np.ndarray:
        """The most normal force each contact can carry on its own [N], shape (n,): its own cap,
        or its effector's cap when that is lower."""
        limits = self.max_force.copy()
        for name, cap in self.effector_limits.items():
            members = self.members(name)
            limits[members] = np.minimum(limits[members], cap)
        return limits

    def edge_wrenches(self, members: np.ndarray | None = None) -> np.ndarray:
        """Wrenches of pyramid edges at :meth:`single_contact_limits`, shape (n, edges, 6).

        Moments are about :attr:`reference` [N, N m]; ``members`` selects contacts (all by
        default).
        """
        if members is None:
            members = np.arange(len(self))
        directions = edge_directions(self.normals[members], self.mu[members], self.edges)
        forces = self.single_contact_limits()[members, None, None] * directions
        return edge_wrenches(self.positions[members], forces, self.reference)

    def members(self, effector: str) -> np.ndarray:
        """Indices of the contacts that belong to ``effector``."""
        return np.flatnonzero(self.effector_index == self.effectors.index(effector))


def _check_effector_limits(
    effector_limits: Mapping[str, float] | None, effectors: tuple[str, ...], allow_unused: bool
) -> dict[str, float]:
    if effector_limits is None:
        return {}
    if not isinstance(effector_limits, Mapping):
        raise StabilityInputError.for_field("effector_limits", effector_limits,
                                            "a mapping of effector names to caps [N]")
    limits = {}
    for name, cap in effector_limits.items():
        if not isinstance(name, str):
            raise StabilityInputError.for_field("effector_limits", name,
                                                "keys that are effector names (str)")
        cap = positive(f"effector_limits[{name!r}]", cap)
        if name in effectors:
            limits[name] = cap
        elif not allow_unused:
            raise unknown_effector(
                name, effectors,
                "pass allow_unused_limits=True to allow limits of limbs that are not in contact",
            )
        # else: a limit on an effector with no contact constrains nothing (a swinging limb)
    return limits


def unknown_effector(name: str, effectors: tuple[str, ...], remedy: str) -> UnknownEffectorError:
    """The error for a limit on ``name``, which no contact belongs to; ``remedy`` says what a
    caller that means it (a limit on a limb not in contact) does instead."""
    close = difflib.get_close_matches(name, effectors, n=1, cutoff=0.6)
    suggestion = close[0] if close else None
    hint = f"; did you mean {suggestion!r}?" if suggestion else ""
    return UnknownEffectorError(
        f"effector_limits names {name!r}, but no contact belongs to that effector; the "
        f"contacts' effectors are {', '.join(map(repr, effectors))}{hint} ({remedy})",
        name=name,
        known=effectors,
        suggestion=suggestion,
    )
