"""The suite's own scheduling under pytest-xdist (conftest): files that share
an expensive session fixture form one unit of work, and units are handed out
longest first by the recorded durations, after the starters (issue 22: the
test command's wall time on two cores)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import SimpleNamespace

import conftest

TESTS = Path(__file__).parent


def test_each_shared_unit_file_uses_the_fixture_its_unit_names():
    """A file grouped for a session fixture that it does not use would only
    make its unit longer (and the grouping is stale)."""
    for path, fixture in conftest._SHARED_UNITS.items():
        text = (TESTS.parent / path).read_text()
        assert re.search(rf"\b{fixture}\b", text), (path, fixture)


def test_recorded_durations_name_only_existing_test_files():
    recorded = json.loads(conftest._DURATIONS.read_text())
    missing = [p for p in recorded if not (TESTS.parent / p).is_file()]
    assert not missing, f"tests/durations.json names files that are gone: {missing}"
    assert all(v >= 0 for v in recorded.values())


def test_units_are_ordered_longest_first_and_stay_together(monkeypatch, tmp_path):
    """The order the scheduler hands out: by unit, longest first, a unit's
    tests together and in their order; an unrecorded file counts as longest."""
    durations = tmp_path / "durations.json"
    durations.write_text(
        json.dumps(
            {
                "tests/test_a.py": 1.0,
                "tests/test_b.py": 5.0,
                "tests/test_docs.py": 2.0,
                "tests/test_startup.py": 2.5,
            }
        )
    )
    monkeypatch.setattr(conftest, "_DURATIONS", durations)
    monkeypatch.setattr(conftest, "_STARTERS", ())
    ids = [
        "tests/test_a.py::t1",
        "tests/test_a.py::t2",
        "tests/test_b.py::t1",
        "tests/test_docs.py::t1",
        "tests/test_new.py::t1",
        "tests/test_startup.py::t1",
        "tests/test_startup.py::t2",
    ]
    items = [SimpleNamespace(nodeid=i) for i in ids]
    conftest.pytest_collection_modifyitems(None, None, items)
    assert [i.nodeid for i in items] == [
        "tests/test_new.py::t1",  # unrecorded: first
        "tests/test_b.py::t1",  # 5 s
        "tests/test_docs.py::t1",  # the reproduction unit: 2 + 2.5 s
        "tests/test_startup.py::t1",
        "tests/test_startup.py::t2",
        "tests/test_a.py::t1",  # 1 s
        "tests/test_a.py::t2",
    ]


def test_the_starters_come_first_in_their_order(monkeypatch):
    """:data:`conftest._STARTERS` are handed out before every other unit
    (an unrecorded file included), in their order; the rest longest first."""
    monkeypatch.setattr(conftest, "_STARTERS", ("tests/test_b.py", "tests/test_a.py"))
    ids = ["tests/test_a.py::t1", "tests/test_new.py::t1", "tests/test_b.py::t1"]
    items = [SimpleNamespace(nodeid=i) for i in ids]
    conftest.pytest_collection_modifyitems(None, None, items)
    assert [i.nodeid for i in items] == [
        "tests/test_b.py::t1",
        "tests/test_a.py::t1",
        "tests/test_new.py::t1",
    ]


def test_the_starters_are_test_files():
    assert all((TESTS.parent / p).is_file() for p in conftest._STARTERS)
