"""Named layouts: the Layout object, and the names the compiled code reads."""

from __future__ import annotations

import numpy as np
import pytest

import discwalker as dw
from conftest import robot
from discwalker.closedloop import layout as L
from discwalker.description.params import PARAM_NAMES
from discwalker.dynamics.codegen import Layout
from discwalker.dynamics.structure import POINT_NAMES


def test_a_layout_gives_offsets_slices_and_constants_by_name():
    lay = Layout("block", ["a", ("v", 3), "b"])
    assert (lay["a"], lay["v"], lay["b"], len(lay)) == (0, 1, 4, 5)
    assert lay.slice("v") == slice(1, 4) and lay.slice("b", start=10) == slice(14, 15)
    assert lay.names == ("a", "v", "b") and lay.size_of("v") == 3 and "v" in lay
    longer = lay.extended("longer", [("w", 2)])
    assert longer.slice("w") == slice(5, 7) and longer["b"] == 4
    ns = {}
    exec(lay.constants("X_"), ns)
    assert (ns["X_A"], ns["X_V"], ns["X_B"], ns["X_LEN"]) == (0, 1, 4, 5)


def test_a_layout_refuses_bad_names():
    with pytest.raises(ValueError, match="named twice"):
        Layout("block", ["a", "a"])
    with pytest.raises(ValueError, match="size -1"):
        Layout("block", [("a", -1)])
    with pytest.raises(KeyError, match="block has no slot 'c'"):
        Layout("block", ["a", "b"])["c"]
    with pytest.raises(ValueError, match="clashes"):
        Layout("block", ["len"]).constants("X_")


@pytest.mark.parametrize("name", ["compass_gait", "compass_disc", "torso_disc"])
def test_generated_names_point_at_the_named_slots(name):
    r = robot(name)
    k = r.kernels
    for i, p in enumerate(PARAM_NAMES):
        assert getattr(k, f"P_{p.upper()}") == i
    q = np.linspace(-0.3, 0.4, r.n)
    pts = r.points(q)
    for pt in POINT_NAMES:
        np.testing.assert_array_equal(pts[getattr(k, f"PT_{pt.upper()}")], r.point(pt, q))
    # the total mass: the sum of the body masses of the description
    prm = r.params
    masses = [prm.leg.mass, prm.leg.mass, prm.hip_mass]
    masses += [prm.torso.mass] if prm.torso else []
    masses += [prm.disc.mass] if prm.disc else []
    assert k.total_mass(r.p) == pytest.approx(sum(masses), rel=1e-15)


def test_the_packed_data_vector_follows_its_header():
    loop = dw.ClosedLoop(robot("compass_disc"))
    data = loop.data()
    H = L.HEADER
    assert data[H["size"]] == data.size
    # every block starts after the header and inside the vector
    blocks = [k for k in H.names if k not in ("size", "kind", "same_model", "law", "estimate")]
    starts = sorted(int(data[H[k]]) for k in blocks if data[H[k]] >= 0)
    assert starts[0] == len(H) and starts[-1] < data.size and len(set(starts)) == len(starts)
    # the law's address is this process's cfunc (the compiled loop calls it there);
    # no sensor suite, no estimator's
    assert data[H["law"]] == loop.loop.law.address > 0 and data[H["estimate"]] == 0.0
    # the plant's parameters sit where the compiled code reads them
    o = int(data[H["plant"]])
    k = loop.plant.kernels
    assert data[o + k.P_SLOPE] == loop.plant.params.environment.slope
    assert data[o + k.P_GRAVITY] == loop.plant.params.environment.gravity
