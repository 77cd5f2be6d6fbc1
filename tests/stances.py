"""Seeded random stances shared by the stability tests."""

from __future__ import annotations

import numpy as np

from stability import Contact

EFFECTORS = ("left_hand", "right_hand", "left_foot", "right_foot")


def random_stance(
    rng: np.random.Generator,
    n_contacts: int,
    *,
    n_effectors: int | None = None,
    mu_range: tuple[float, float] = (0.2, 0.8),
) -> list[Contact]:
    """Contacts spread over a ladder-sized box with upward-leaning random normals."""
    n_effectors = n_contacts if n_effectors is None else n_effectors
    contacts = []
    for index in range(n_contacts):
        position = rng.uniform([-0.3, -0.3, 0.0], [0.3, 0.3, 1.5])
        normal = rng.normal(size=3)
        normal[2] = abs(normal[2]) + 0.3
        contacts.append(
            Contact(
                position,
                normal,
                float(rng.uniform(*mu_range)),
                float(rng.uniform(50.0, 400.0)),
                f"effector_{index % n_effectors}",
            )
        )
    return contacts


def random_com(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform([-0.3, -0.3, 0.5], [0.3, 0.3, 1.2])


def balanced_stance(
    rng: np.random.Generator,
    n_contacts: int,
    *,
    n_effectors: int | None = None,
    mass: float = 48.0,
) -> tuple[list[Contact], np.ndarray]:
    """A random stance and CoM whose limits are rescaled so that the exact strength ratio is
    uniform in [0.6, 1.6]: about half the cases are stable, and the ratio is near 1.

    Needs ``n_contacts >= 3``: fewer point contacts hold a CoM only on a set of measure zero.
    """
    from stability import evaluate

    if n_contacts < 3:
        raise ValueError(f"balanced_stance needs n_contacts >= 3, got {n_contacts}")
    for _ in range(1000):
        contacts = random_stance(rng, n_contacts, n_effectors=n_effectors)
        com = random_com(rng)
        ratio = evaluate(contacts, com, mass).strength_ratio
        if np.isfinite(ratio) and ratio > 0:
            break
    else:
        raise RuntimeError("no supportable random stance in 1000 draws")
    scale = ratio / rng.uniform(0.6, 1.6)
    scaled = [
        Contact(c.position, c.normal, c.mu, c.max_force * scale, c.effector) for c in contacts
    ]
    return scaled, com
