"""The public API of ``wheelbot_cas`` (its ``__all__``): every name resolves and is documented."""

from __future__ import annotations

import inspect
import subprocess
import sys

import pytest

import wheelbot_cas


@pytest.mark.parametrize("name", wheelbot_cas.__all__)
def test_public_name_resolves_and_has_a_numpydoc_docstring(name):
    obj = getattr(wheelbot_cas, name)
    doc = inspect.getdoc(obj)
    assert doc, f"wheelbot_cas.{name} has no docstring"
    if inspect.isfunction(obj):
        params = [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]
        if params:
            assert "Parameters\n----------" in doc, f"wheelbot_cas.{name}: numpydoc 'Parameters' section missing"
            for p in params:
                assert p.lstrip("*") in doc, f"wheelbot_cas.{name}: parameter {p!r} not documented"


def test_import_is_cheap_and_reads_nothing():
    """``import wheelbot_cas`` imports neither CasADi nor matplotlib (names resolve on first use)."""
    code = "import sys, wheelbot_cas; print(sorted(m for m in ('casadi', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        wheelbot_cas.nope  # noqa: B018
