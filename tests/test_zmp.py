import numpy as np
import pytest

from stability import (
    STANDARD_GRAVITY,
    Contact,
    ContactSet,
    NotApplicableError,
    disturbance_wrench,
    support_polygon,
)
from stability.zmp import contact_plane, zero_moment_point

MASS = 50.0


def flat_feet(height=0.0):
    return [
        Contact([x, y, height], [0, 0, 1], 0.8, 1e4, "feet")
        for x in (-0.1, 0.15)
        for y in (-0.2, 0.2)
    ]


def zmp_of(contacts, com, **load):
    contact_set = ContactSet.build(contacts)
    wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference, **load)
    return zero_moment_point(contact_plane(contact_set), wrench, contact_set.reference)


def test_static_zmp_is_the_com_projection():
    point = zmp_of(flat_feet(0.05), [0.03, -0.07, 0.9])
    np.testing.assert_allclose(point, [0.03, -0.07, 0.05], atol=1e-12)


def test_zmp_with_acceleration_follows_the_cart_table_model():
    # Flat ground: x_zmp = x - z_c * xdd / (g + zdd) (Kajita's cart-table model).
    com = np.array([0.02, 0.01, 0.8])
    acceleration = np.array([0.5, -0.3, 0.2])
    point = zmp_of(flat_feet(), com, com_acceleration=acceleration)
    expected = com[:2] - com[2] * acceleration[:2] / (STANDARD_GRAVITY + acceleration[2])
    np.testing.assert_allclose(point[:2], expected, atol=1e-12)


def test_no_zmp_when_falling_freely():
    assert zmp_of(flat_feet(), [0, 0, 1], com_acceleration=[0, 0, -12.0]) is None


def test_support_polygon_is_the_hull_of_the_feet():
    polygon = support_polygon(flat_feet())
    assert polygon.polygon.area == pytest.approx(0.25 * 0.4)
    assert polygon.contains(np.array([[0.0, 0.0, 3.0]]))[0]
    assert not polygon.contains(np.array([[0.2, 0.0, 0.0]]))[0]


def test_zmp_refuses_non_coplanar_contacts():
    contacts = flat_feet() + [Contact([0, 0, 1], [1, 0, 0], 0.4, 100.0, "left_hand")]
    with pytest.raises(NotApplicableError, match="one common normal"):
        support_polygon(contacts)
    stepped = flat_feet() + [Contact([0, 0, 0.2], [0, 0, 1], 0.4, 100.0, "left_hand")]
    with pytest.raises(NotApplicableError, match="heights along it differ"):
        support_polygon(stepped)
