import numpy as np
import pytest

from stability import Contact, StabilityInputError, com_region, evaluate, support_polygon
from stability.examples import ladder_stance

MASS = 48.0


@pytest.mark.parametrize("per_limb", [1, 2])
def test_contains_agrees_with_evaluate(per_limb):
    contacts = ladder_stance(per_limb, mass=MASS, hand_limit=90.0)
    limits = {"left_hand": 120.0, "right_hand": 120.0}
    region = com_region(contacts, MASS, effector_limits=limits, tolerance=1e-3)
    assert not region.empty and region.polygon.area > 0.01
    rng = np.random.default_rng(per_limb)
    coms = np.column_stack(
        [rng.uniform(-0.6, 0.2, 300), rng.uniform(-0.5, 0.5, 300), rng.uniform(0.2, 1.4, 300)]
    )
    distance = region.polygon.signed_distance(region.frame.project(coms))
    inside = region.contains(coms)
    verdicts = np.array([evaluate(contacts, c, MASS, effector_limits=limits).stable for c in coms])
    # Inside the inner polygon: certainly feasible.
    assert np.all(verdicts[inside])
    # Beyond an edge by more than the tolerance: certainly infeasible.
    assert not np.any(verdicts[distance > region.tolerance])
    assert inside.sum() > 30 and (~inside).sum() > 30


def test_flat_ground_region_is_the_support_polygon():
    corners = [(x, y) for x in (-0.1, 0.12) for y in (-0.15, 0.15)]
    contacts = [Contact([x, y, 0.0], [0, 0, 1], 1.0, 1e5, "feet") for x, y in corners]
    region = com_region(contacts, MASS, tolerance=1e-4)
    expected = support_polygon(contacts).polygon
    assert region.polygon.area == pytest.approx(expected.area, rel=1e-3)
    # Every support-polygon corner lies on the region's boundary, within the tolerance.
    world = np.column_stack([np.asarray(corners), np.zeros(4)])
    distance = region.polygon.signed_distance(region.frame.project(world))
    assert np.all(np.abs(distance) <= 2e-4)


def test_region_height_does_not_matter_and_batch_matches_single():
    contacts = ladder_stance(1, mass=MASS, hand_limit=100.0)
    region = com_region(contacts, MASS)
    low = np.array([[-0.2, 0.0, 0.1], [-0.5, 0.0, 0.1]])
    high = low + [0.0, 0.0, 3.0]
    np.testing.assert_array_equal(region.contains(low), region.contains(high))
    assert [bool(region.contains(c)[0]) for c in low] == list(region.contains(low))


def test_unsupportable_stance_gives_an_empty_region():
    # One hand contact pulling sideways only: gravity cannot be resisted anywhere.
    contacts = [Contact([0, 0, 1], [1, 0, 0], 0.0, 100.0, "left_hand")]
    region = com_region(contacts, MASS)
    assert region.empty
    assert not region.contains(np.zeros((5, 3))).any()


def test_bad_region_inputs():
    contacts = ladder_stance(1)
    with pytest.raises(StabilityInputError, match="gravity must be non-zero"):
        com_region(contacts, MASS, gravity=[0, 0, 0])
    with pytest.raises(StabilityInputError, match="tolerance must be > 0"):
        com_region(contacts, MASS, tolerance=0.0)
    region = com_region(contacts, MASS)
    with pytest.raises(StabilityInputError, match=r"com must have shape \(n, 3\)"):
        region.contains(np.zeros((4, 2)))
