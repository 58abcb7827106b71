"""The byte-compared generated files do not depend on the CPU's vector math.

numpy picks AVX2 or AVX-512 code for its math functions and its sort at run time, so a
value computed through them can differ in the last bit between an AMD (AVX2) and an Intel
(AVX-512) machine. The generators use correctly rounded functions and stable tie-breaking
(:mod:`wheelbot_cas.base.stable`) instead. These tests regenerate the committed text files in a
subprocess where numpy runs its *baseline* code only (``NPY_DISABLE_CPU_FEATURES`` set to
every dispatchable feature this CPU has) and require the committed bytes; the rest of the
suite regenerates them with numpy's best code for this CPU and requires the same bytes.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wheelbot_cas.base import stable
from wheelbot_cas.verify.audit import without_timings
from wheelbot_cas.verify.mutation import MEASURED

ROOT = Path(__file__).resolve().parents[1]


def _numpy_features_above_baseline() -> list[str]:
    try:
        from numpy._core import _multiarray_umath as m
    except ImportError:  # numpy < 2
        from numpy.core import _multiarray_umath as m
    return [f for f in m.__cpu_dispatch__ if m.__cpu_features__.get(f)]


def _regenerate(tmp_path: Path, *commands: str) -> Path:
    env = dict(os.environ)
    features = _numpy_features_above_baseline()
    if features:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(features)
    env.pop("NPY_ENABLE_CPU_FEATURES", None)
    for cmd in commands:
        out = tmp_path / cmd
        if cmd == "verify":  # the committed measured mutation run is an input the sheet quotes (mutation.MEASURED)
            shutil.copytree(ROOT / "symbolic" / MEASURED, out / MEASURED)
        proc = subprocess.run(
            [sys.executable, "-m", "wheelbot_cas", cmd, "--out", str(out)],
            capture_output=True,
            text=True,
            env=env,
            cwd=tmp_path,
        )
        assert proc.returncode == 0, proc.stderr[-3000:]
    return tmp_path


def _same_text(committed: Path, fresh: Path, names: list[str]):
    for name in names:
        a, b = (committed / name).read_text(), (fresh / name).read_text()
        if name.endswith("claims.json"):
            assert without_timings(json.loads(a)) == without_timings(json.loads(b)), f"{committed.name}/{name}"
        else:
            assert a == b, f"{committed.name}/{name} differs when numpy runs its baseline code"


@pytest.mark.slow
def test_codegen_verify_report_do_not_depend_on_numpy_vector_code(tmp_path):
    out = _regenerate(tmp_path, "codegen", "verify", "report")
    cg = ROOT / "codegen"
    texts = [p.relative_to(cg).as_posix() for p in cg.rglob("*") if p.is_file() and "build" not in p.parts]
    # FOOTPRINT.md is measured on the ARM tools by its own command (python -m wheelbot_cas.codegen.footprint)
    texts = [t for t in texts if not t.endswith(".png") and t != "FOOTPRINT.md"]
    _same_text(cg, out / "codegen", texts)
    folder = ROOT / "symbolic" / "counterexamples"
    cex = sorted(f"counterexamples/{p.name}" for p in folder.iterdir() if p.suffix in (".toml", ".json"))
    _same_text(ROOT / "symbolic", out / "verify", ["README.md", "errata.md", "claims.json", *cex])
    _same_text(ROOT / "reports", out / "report", ["README.md", "metrics.json"])


@pytest.mark.slow
def test_compare_does_not_depend_on_numpy_vector_code(tmp_path):
    out = _regenerate(tmp_path, "compare")
    _same_text(ROOT / "reports", out / "compare", ["compare.md", "compare.json"])


# --- the rules themselves ---------------------------------------------------------------------
def test_correctly_rounded_functions_match_exact_values():
    import mpmath

    x = np.array([-700.0, -3.5, -1e-300, 0.0, 1e-12, 0.5, 2.0, 700.0])
    with mpmath.workprec(300):
        for fn, ref in ((stable.exp, mpmath.exp), (stable.sin, mpmath.sin), (stable.cos, mpmath.cos)):
            if fn is not stable.exp:
                x = np.append(x, 12345.678)  # far from 0: argument reduction by the exact π
            got = fn(x)
            for xi, gi in zip(x, got, strict=True):
                exact = ref(mpmath.mpf(float(xi)))
                # the nearest double: no other double is closer to the exact value
                assert abs(mpmath.mpf(gi) - exact) <= abs(mpmath.mpf(np.nextafter(gi, np.inf)) - exact)
                assert abs(mpmath.mpf(gi) - exact) <= abs(mpmath.mpf(np.nextafter(gi, -np.inf)) - exact)
    assert stable.hypot(3.0, 4.0) == 5.0
    # the double nearest π is below π, and its negative above −π: both are their own wrap
    assert stable.wrap_angle(np.pi) == np.pi and stable.wrap_angle(-np.pi) == -np.pi
    with mpmath.workprec(300):
        assert stable.wrap_angle(7.0) == float(mpmath.mpf(7) - 2 * mpmath.pi)


def test_stable_order_breaks_near_ties_by_index():
    v = [1.0, 2.0 + 1e-16, 2.0, 0.5, 2.0 - 4e-16, float("nan")]
    assert list(stable.stable_order(v, descending=True)) == [1, 2, 4, 0, 3, 5]
    assert list(stable.stable_order(v)) == [3, 0, 1, 2, 4, 5]
    assert stable.stable_argmax([0.0, 1e-17, -1e-18]) == 1  # 12 significant digits of 1e-17 still > 0
    assert stable.stable_argmax([3.0, 3.0 * (1 + 1e-15)]) == 0
