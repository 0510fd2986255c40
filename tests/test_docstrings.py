"""Every public function, class and method of discwalker has a docstring."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import discwalker


def public_objects():
    for info in pkgutil.walk_packages(discwalker.__path__, "discwalker."):
        name = info.name
        if any(part.startswith("_") for part in name.split(".")[1:]):
            continue
        mod = importlib.import_module(name)
        for attr, obj in vars(mod).items():
            if attr.startswith("_") or getattr(obj, "__module__", None) != name:
                continue
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{name}.{attr}", obj
                if inspect.isclass(obj):
                    for m, f in vars(obj).items():
                        if m.startswith("_") or not inspect.isfunction(f):
                            continue
                        yield f"{name}.{attr}.{m}", f


def test_every_public_function_has_a_docstring():
    missing = [n for n, o in public_objects() if not (o.__doc__ or "").strip()]
    assert not missing, "missing docstrings:\n" + "\n".join(missing)
