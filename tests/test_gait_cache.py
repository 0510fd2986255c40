"""The shipped reference gaits (``app/gait_cache.py``, "Reference gaits").

Reference for the tolerance: the spread of the paper's gait design across
machines and BLAS builds measured while recording them (module docstring of
``app.gait_cache``): period 0.6726478 / 0.6726528 / 0.6726917 s, i.e. at most
5.8e-5 relative (OpenBLAS's single-thread path).  A fresh design on any
machine must come within a few times that of the shipped one; a change of the
design code that moves the design further fails here (then re-record:
``python -m discwalker.app.record_gaits``, and regenerate the documents).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from discwalker.app import gait_cache as gc
from discwalker.app import record_gaits as rg
from discwalker.app.experiment import Experiment

#: relative agreement of a fresh design with its reference (see module docstring)
DESIGN_SPREAD = 3e-4


def test_every_reference_gait_is_found_for_its_request_and_none_is_orphaned():
    requests = rg.reference_requests()
    keys = {gc.reference_key(m, st) for m, st in requests}
    files = {p.stem for p in gc.REFERENCE_DIR.glob("*.json")}
    assert files == keys, (files ^ keys, "re-record: python -m discwalker.app.record_gaits")
    for model, st in requests:
        ref = gc.reference_gait(model, st)
        assert ref is not None
        want = json.loads(json.dumps(st.to_dict()))
        got = ref.to_dict()["settings"]
        assert {k: got[k] for k in want} == want
    # the default request of the paper's robot, as every command makes it
    exp = Experiment.from_values({})
    g = exp.gait(exp.model())
    assert g.to_dict() == gc.reference_gait(exp.model(), exp.design_settings()).to_dict()


def test_no_cache_designs_anew_and_other_requests_are_not_served(monkeypatch, tmp_path):
    import discwalker.gait.design as design

    monkeypatch.setenv("DISCWALKER_CACHE_DIR", str(tmp_path))
    calls = []

    def fake_design(model, settings):
        calls.append(settings)
        return gc.reference_gait(model, exp.design_settings())

    monkeypatch.setattr(design, "design_gait", fake_design)
    exp = Experiment.from_values({})
    model, st = exp.model(), exp.design_settings()
    gc.cached_gait(model, st)
    assert calls == []  # served from the reference
    gc.cached_gait(model, st, use_cache=False)
    assert calls == [st]  # --no-cache: designed
    other = Experiment.from_values({"step_angle": 11.0})
    assert gc.reference_gait(model, other.design_settings()) is None


@pytest.mark.slow
def test_a_fresh_design_agrees_with_the_reference_to_the_design_spread():
    """The session's fresh design of the paper's gait (``conftest.designed``:
    the same robot and settings as the experiment's default) against the
    shipped reference."""
    from conftest import designed, robot
    from discwalker.gait.settings import DesignSettings

    exp = Experiment.from_values({})
    model, st = exp.model(), exp.design_settings()
    assert st == DesignSettings(step_angle=np.radians(12.0))
    assert model.params.to_dict() == robot("compass_disc").params.to_dict()
    ref = gc.reference_gait(model, st)
    fresh = designed("compass_disc", 12)
    for k in ("period", "step_length", "effort"):
        a, b = fresh.info[k], ref.info[k]
        assert abs(a - b) <= DESIGN_SPREAD * abs(b), (k, a, b)
    assert fresh.q_minus == pytest.approx(ref.q_minus, rel=DESIGN_SPREAD)
    s = np.linspace(ref.q_plus, ref.q_minus, 50)
    np.testing.assert_allclose(fresh.V(s)[0], ref.V(s)[0], rtol=DESIGN_SPREAD)
    np.testing.assert_allclose(fresh.shape_ref(s)[0], ref.shape_ref(s)[0], atol=DESIGN_SPREAD)
