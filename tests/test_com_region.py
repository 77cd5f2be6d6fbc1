import numpy as np
import pytest
from scipy.optimize import linprog

import stability.backend as backend
from stability import (
    STANDARD_GRAVITY,
    Contact,
    StabilityInputError,
    com_region,
    evaluate,
    support_polygon,
)
from stability.examples import ladder_stance
from tests.test_lp import unit_edges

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
    zero = r"gravity = \[0\.0, 0\.0, 0\.0\]: expected a non-zero vector"
    with pytest.raises(StabilityInputError, match=zero):
        com_region(contacts, MASS, gravity=[0, 0, 0])
    with pytest.raises(StabilityInputError, match=r"tolerance = 0\.0: expected a number > 0"):
        com_region(contacts, MASS, tolerance=0.0)
    region = com_region(contacts, MASS)
    flat = r"com = \[\[0\.0, 0\.0\], .*: expected an array of shape \(3,\) or \(n, 3\)"
    with pytest.raises(StabilityInputError, match=flat):
        region.contains(np.zeros((4, 2)))


def reference_extent(contacts, mass, direction, limits=None):
    """max direction . c_xy over CoMs c (at any height) the stance holds with every cap at its
    value: an LP over edge forces [N] and c_xy, written independently (gravity along -z)."""
    weight = mass * STANDARD_GRAVITY
    columns, owner = [], []
    for i, contact in enumerate(contacts):
        for e in unit_edges(contact.normal, contact.mu, 4):
            columns.append(np.r_[e, np.cross(contact.position, e)])
            owner.append(i)
    owner = np.array(owner)
    k = len(owner)
    # sum f_k (e, p x e) + (0, 0, -W) + (c x (0, 0, -W)) = 0, c = (x, y, z): the moment of
    # gravity is (-W y, W x, 0); z drops out.
    A_eq = np.zeros((6, k + 2))
    A_eq[:, :k] = np.array(columns).T
    A_eq[3, k + 1] = -weight
    A_eq[4, k] = weight
    b_eq = np.array([0, 0, weight, 0, 0, 0])
    rows = [np.r_[(owner == i).astype(float), 0, 0] for i in range(len(contacts))]
    caps = [c.max_force for c in contacts]
    for name, cap in (limits or {}).items():
        members = [i for i, c in enumerate(contacts) if c.effector == name]
        rows.append(np.r_[np.isin(owner, members).astype(float), 0, 0])
        caps.append(cap)
    result = linprog(np.r_[np.zeros(k), -np.asarray(direction)], A_ub=np.array(rows),
                     b_ub=np.array(caps), A_eq=A_eq, b_eq=b_eq,
                     bounds=[(0, None)] * k + [(None, None)] * 2)
    assert result.status == 0, result.message
    return -result.fun


@pytest.mark.parametrize("per_limb", [1, 3])
def test_region_edges_match_an_independent_lp(per_limb):
    """Along every edge normal: the polygon's offset is reached by a feasible CoM, and the
    true extent is at most the tolerance beyond it."""
    contacts = ladder_stance(per_limb, mass=MASS, hand_limit=90.0)
    limits = {"left_hand": 150.0, "right_hand": 150.0}
    region = com_region(contacts, MASS, effector_limits=limits, tolerance=1e-3)
    # gravity along -z: the frame's axes are world x and y
    np.testing.assert_allclose(region.frame.axes, [[1, 0, 0], [0, 1, 0]], atol=1e-12)
    origin = region.frame.origin[:2]
    for normal, offset in zip(region.polygon.normals, region.polygon.offsets, strict=True):
        true = reference_extent(contacts, MASS, normal, limits) - normal @ origin
        assert offset <= true + 1e-6
        assert true <= offset + region.tolerance + 1e-6


class _PerturbedModel:
    """A daqp model whose answers are moved by ``shift`` (outside the feasibility check) or
    whose exit flag is replaced."""

    def __init__(self, shift=0.0, flag=None):
        self.model = backend.daqp.Model()
        self.shift = shift
        self.flag = flag

    def __getattr__(self, name):
        return getattr(self.model, name)

    def __setattr__(self, name, value):
        if name in ("model", "shift", "flag"):
            object.__setattr__(self, name, value)
        else:
            setattr(self.model, name, value)

    def solve(self):
        x, fval, flag, info = self.model.solve()
        return x + self.shift, fval, flag if self.flag is None else self.flag, info


class _FakeDaqp:
    def __init__(self, **kwargs):
        self.kwargs = kwargs

    def Model(self):  # daqp's name
        return _PerturbedModel(**self.kwargs)


@pytest.mark.parametrize("kwargs", [{"shift": 1e-3}, {"flag": -1}])
def test_daqp_answers_that_fail_the_check_are_solved_by_highs(monkeypatch, kwargs):
    """Forced fallback: perturbed daqp answers (or a false "infeasible") go to HiGHS, and
    the region is the one daqp's honest answers give."""
    contacts = ladder_stance(1, mass=MASS, hand_limit=100.0)
    honest = com_region(contacts, MASS)
    assert honest.fallback_lps == 0
    monkeypatch.setattr(backend, "daqp", _FakeDaqp(**kwargs))
    forced = com_region(contacts, MASS)
    assert forced.fallback_lps == forced.lp_count
    assert forced.polygon.area == pytest.approx(honest.polygon.area, rel=1e-3)
