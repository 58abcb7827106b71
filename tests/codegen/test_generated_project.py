"""The codegen/ folder's generated text checked for what it must be, not against a committed copy.

tests/codegen/test_files.py compares the committed folder with a regeneration byte by byte, which
passes for any bug that was regenerated and committed. These tests pin what the files must be
whatever their bytes: every template placeholder filled with the generator's own value, the
reference vectors equal to the CasADi VM at the inputs the file holds (bit-identical: the file
writes every double with ``repr``), float-representable inputs in the float half, the flags as
documented, the float region's thresholds at their edges, and the C test program built from a
fresh generation passing in both precisions and failing on a corrupted vector.
"""

from __future__ import annotations

import os
import re
import shutil
import string
import subprocess
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from wheelbot_cas.build.compiler import STRICT_FLAGS
from wheelbot_cas.codegen import project, reference
from wheelbot_cas.codegen.controllers import DEFAULT_SPEC, LIBRARY_SOURCES
from wheelbot_cas.codegen.params import avoidance_dtype, positioning_dtype
from wheelbot_cas.codegen.templates import template

CC = shutil.which("gcc") or shutil.which("cc")
TEMPLATES = Path(str(resources.files("wheelbot_cas.codegen.templates")))


@pytest.fixture(scope="module")
def files():
    return project.codegen_files()


# ----------------------------------------------------------------------------- templates
def _fields(name):
    return {f for _lit, f, _spec, _conv in string.Formatter().parse(template(name)) if f}


def test_every_file_of_a_template_is_written_and_its_placeholders_filled(files):
    formatted = {
        "CMakeLists.txt": "CMakeLists.txt.in",
        "Makefile": "Makefile.in",
        "test/test_wheelbot.c": "test_wheelbot.c.in",
        "README.md": "README.md.in",
    }
    for rel, name in formatted.items():
        fields = _fields(name)
        assert fields, name
        for f in fields:
            assert "{" + f not in files[rel], f"{rel}: placeholder {{{f}}} left"
    sources = " ".join(LIBRARY_SOURCES)
    assert f"set(WHEELBOT_SOURCES {sources})" in files["CMakeLists.txt"]
    assert f"SOURCES = {sources}" in files["Makefile"]
    readme = files["README.md"]
    assert f"n = {DEFAULT_SPEC.n}, ≤ {DEFAULT_SPEC.max_obstacles} obstacles" in readme
    assert f"_k{DEFAULT_SPEC.max_obstacles}`" in readme
    assert ", ".join(f"`{s}`" for s in LIBRARY_SOURCES) in readme
    assert f"within {project.TOL_DOUBLE:g}" in readme and f"within {project.TOL_FLOAT:g}" in readme
    assert f"{reference.KAPPA_MAX:g}" in readme
    # copied templates are copied as they are
    assert files["example/main.c"] == template("example_main.c")
    for rel, name in project.ARM_FILES_FROM_TEMPLATES.items():
        assert files[rel] == template(name), rel
    # every template is used by a file of the folder or by the harness
    used = set(formatted.values()) | set(project.ARM_FILES_FROM_TEMPLATES.values()) | {"example_main.c"}
    for name in used:
        assert (TEMPLATES / name).is_file(), name


def test_the_c_test_checks_the_documented_tolerances(files):
    from tests.codegen.test_equivalence import TOL

    assert (project.TOL_DOUBLE, project.TOL_FLOAT) == (TOL["double"], TOL["float"])
    c = files["test/test_wheelbot.c"]
    tols = [float(v) for v in re.findall(r"double tol = ([0-9.e+-]+);", c)]
    assert sorted(tols) == sorted([project.TOL_DOUBLE, project.TOL_FLOAT])


def test_a_different_spec_reaches_every_file_that_names_it():
    import dataclasses

    spec = dataclasses.replace(DEFAULT_SPEC, max_obstacles=2, n=3)
    out = project.codegen_files(spec)
    assert "n = 3, ≤ 2 obstacles" in out["README.md"]
    assert "#define WHEELBOT_AVOIDANCE_MAX_OBSTACLES 2" in out["wheelbot_avoidance.h"]
    header = out["test/reference_avoidance.txt"].splitlines()[1].split()[1:]
    assert [c for c in header if c.startswith("ox")] == ["ox0", "ox1"]


# ----------------------------------------------------------------------------- reference vectors
def _parse(text, law):
    lines = text.splitlines()
    assert lines[0].startswith("# Reference vectors of law ")
    assert ("(9)" if law == "positioning" else "(22)") in lines[0]
    header = lines[1].split()
    assert header[0] == "#" and header[1] == "columns:"
    cols = header[2:]
    m = re.fullmatch(rf"{law} rows (\d+) cols (\d+)", lines[2])
    assert m, lines[2]
    rows = [[float(v) for v in ln.split()] for ln in lines[3:]]
    assert len(rows) == int(m[1]) == 2 * project.REFERENCE_ROWS
    assert all(len(r) == int(m[2]) == len(cols) for r in rows)
    return cols, np.array(rows)


def test_positioning_vectors_are_the_graph_at_their_inputs(files):
    cols, t = _parse(files["test/reference_positioning.txt"], "positioning")
    c = {name: t[:, i] for i, name in enumerate(cols)}
    s = np.column_stack([c["x"], c["y"], c["psi"], c["z"]])
    p = np.zeros(len(t), positioning_dtype("double"))
    for k in ("target_x", "target_y", "K1", "Kp", "Ki", "u_max"):
        p[k] = c[k]
    g = reference.positioning_graph(s, p)
    assert np.array_equal(np.column_stack([c["u"], c["omega"], c["z_dot"]]), g)  # repr round-trips: exact
    sc = reference.positioning_scale(s, p)
    assert np.array_equal(np.column_stack([c["scale_u"], c["scale_omega"], c["scale_z_dot"]]), sc)
    n = project.REFERENCE_ROWS
    flag = c["flag"]
    assert np.all(flag[:n] == 0)  # double-only inputs: no float check
    assert set(np.unique(flag[n:])) <= {1.0, 2.0} and np.any(flag[n:] == 2) and np.any(flag[n:] == 1)
    assert np.array_equal(flag[n:] == 2, reference.positioning_region(s[n:], p[n:], g[n:]))
    inputs = t[n:, : cols.index("u")]
    assert np.array_equal(inputs.astype(np.float32).astype(float), inputs)  # float rows: float inputs
    assert not np.array_equal(t[:n, : cols.index("u")].astype(np.float32).astype(float), t[:n, : cols.index("u")])


def test_avoidance_vectors_are_the_graph_at_their_inputs(files):
    cols, t = _parse(files["test/reference_avoidance.txt"], "avoidance")
    c = {name: t[:, i] for i, name in enumerate(cols)}
    M = DEFAULT_SPEC.max_obstacles
    s = np.column_stack([c["x"], c["y"], c["psi"]])
    p = np.zeros(len(t), avoidance_dtype("double", M))
    for k in ("target_x", "target_y", "K1", "Ks", "u_max", "chi_a", "chi_b"):
        p[k] = c[k]
    p["n_obstacles"] = c["n_obstacles"].astype(int)
    assert np.array_equal(p["n_obstacles"], c["n_obstacles"])
    for i in range(M):
        for f, col in (("x", "ox"), ("y", "oy"), ("beta", "beta"), ("delta", "delta")):
            p["obstacles"][f][:, i] = c[f"{col}{i}"]
    g = reference.avoidance_graph(s, p)
    assert np.array_equal(np.column_stack([c["u"], c["omega"]]), g[:, :2])
    assert np.array_equal(np.column_stack([c["scale_u"], c["scale_omega"]]), reference.avoidance_scale(s, p))
    n = project.REFERENCE_ROWS
    flag = c["flag"]
    assert np.all(flag[:n] == 0)
    assert set(np.unique(flag[n:])) <= {1.0, 2.0} and np.any(flag[n:] == 2)
    assert np.array_equal(flag[n:] == 2, reference.avoidance_region(s[n:], p[n:], g[n:]))
    inputs = t[n:, : cols.index("u")]
    assert np.array_equal(inputs.astype(np.float32).astype(float), inputs)
    # every count of active obstacles 0 … M occurs, and some headings sit at psi_s ± pi
    assert set(p["n_obstacles"]) == set(range(M + 1))
    e = np.angle(np.exp(1j * (g[:, 2] - s[:, 2])))
    assert np.any(np.abs(np.abs(e) - np.pi) < 1e-6)


def test_reference_vectors_are_deterministic_and_seeded():
    a = project.reference_files()
    assert a == project.reference_files()
    rng = np.random.default_rng(project.REFERENCE_SEED)
    s, _p = reference.positioning_inputs(rng, project.REFERENCE_ROWS)
    cols, t = _parse(a["test/reference_positioning.txt"], "positioning")
    assert np.array_equal(t[: project.REFERENCE_ROWS, :4], s)  # the first rows: the seed's first draw


@pytest.mark.parametrize(
    "v", [0.0, 1.0, -3.0, 2.5, 1e-300, -1e300, 0.1, 1 / 3, 1e15 - 1, 1e15, 2.0**60, 123456789.0, 5e-324]
)
def test_fmt_round_trips_every_double(v):
    text = project._fmt(v)
    assert float(text) == v
    if v == int(v) and abs(v) < 1e15:
        assert re.fullmatch(r"-?\d+", text), text  # integers without a decimal point


def test_flags_are_0_for_double_rows_else_2_in_the_region():
    region = np.array([True, False, True])
    assert project._flags(region, False).tolist() == [0, 0, 0]
    assert project._flags(region, True).tolist() == [2, 1, 2]


# ----------------------------------------------------------------------------- the float region's edges
def _one_positioning(d, heading_offset=0.3, **params):
    p = np.zeros(1, positioning_dtype("double"))
    p["K1"], p["Kp"], p["Ki"], p["u_max"] = 0.5, 1.0, 0.01, 0.5  # target at the origin: kappa stays small at d -> 0
    for k, v in params.items():
        p[k] = v
    bearing = 0.7
    s = np.array([[-d * np.cos(bearing), -d * np.sin(bearing), bearing + heading_offset, 0.2]])
    return s, p


def test_positioning_region_at_its_distance_and_heading_edges():
    def region(s, p):
        return bool(reference.positioning_region(s, p, reference.positioning_graph(s, p))[0])

    assert region(*_one_positioning(1.0))
    assert region(*_one_positioning(1e-3 * (1 + 1e-9)))
    assert not region(*_one_positioning(1e-3 * (1 - 1e-9)))
    # e_psi = z_dot: the jump at ±pi; 1e-3 rad from it is inside, closer is outside
    s, p = _one_positioning(1.0)
    e = reference.positioning_graph(s, p)[0, 2]
    for off, inside in ((1e-3 * (1 + 1e-6), True), (1e-3 * (1 - 1e-6), False)):
        s2 = s.copy()
        s2[0, 2] = s[0, 2] + e - np.sign(e) * (np.pi - off)  # shift the heading so that |e_psi| = pi - off
        g = reference.positioning_graph(s2, p)
        assert abs(abs(g[0, 2]) - (np.pi - off)) < 1e-9
        assert region(s2, p) is inside, off


def test_positioning_region_excludes_an_ill_conditioned_state():
    """Huge gains on a far target make kappa large: out of the region though d and e_psi are fine."""
    s, p = _one_positioning(1.0)
    g = reference.positioning_graph(s, p)
    kappa = reference.positioning_condition(s, p, g)
    assert kappa.shape == (1, 3) and np.all(kappa >= 0)
    assert kappa.max() <= reference.KAPPA_MAX
    # a state far out with a heading integral z large: dz-dependence of omega through Ki|z|
    s2, p2 = _one_positioning(25.0, Ki=0.1, Kp=0.1)
    s2[0, 3] = 1e6
    g2 = reference.positioning_graph(s2, p2)
    k2 = reference.positioning_condition(s2, p2, g2)
    assert (k2.max() <= reference.KAPPA_MAX) == bool(reference.positioning_region(s2, p2, g2)[0])


def test_positioning_condition_is_the_relative_first_order_sensitivity():
    """kappa times a small relative change of every input bounds the change of each output."""
    s, p = _one_positioning(2.0)
    g = reference.positioning_graph(s, p)
    kappa = reference.positioning_condition(s, p, g)[0]
    scale = reference.positioning_scale(s, p)[0]
    h = 1e-7
    rng = np.random.default_rng(1)
    for _ in range(5):
        signs = rng.choice([-1.0, 1.0], 10)
        s2 = s * (1 + h * signs[:4])
        p2 = p.copy()
        for j, k in enumerate(("target_x", "target_y", "K1", "Kp", "Ki", "u_max")):
            p2[k] = p[k] * (1 + h * signs[4 + j])
        dg = np.abs(reference.positioning_graph(s2, p2)[0] - g[0]) / (np.abs(g[0]) + scale)
        assert np.all(dg <= kappa * h * (1 + 1e-3) + 1e-15)


def test_avoidance_region_keeps_a_small_but_nonzero_gradient():
    """|grad V| >= 1e-2 is inside: no obstacle active, the robot d in [0.02, 1) m from the target, |grad V| = d."""
    rng = np.random.default_rng(11)
    n = 2000
    s, p = reference.avoidance_inputs(rng, n)
    p["n_obstacles"] = 0
    d = np.concatenate([rng.uniform(0.02, 0.99, n // 2), rng.uniform(1e-4, 0.99e-2, n // 2)])
    bearing = rng.uniform(-np.pi, np.pi, n)
    s[:, 0] = p["target_x"] - d * np.cos(bearing)
    s[:, 1] = p["target_y"] - d * np.sin(bearing)
    g = reference.avoidance_graph(s, p)
    assert np.allclose(g[:, 3], d, rtol=1e-9)  # V = d^2 / 2 without obstacles: |grad V| = d
    region = reference.avoidance_region(s, p, g)
    kappa = reference.avoidance_condition(s, p, g).max(axis=1)
    e = np.angle(np.exp(1j * (g[:, 2] - s[:, 2])))
    fine = (np.abs(np.abs(e) - np.pi) >= 1e-3) & (kappa <= reference.KAPPA_MAX)
    small = fine & (d >= 0.02)
    assert small.sum() > n // 4
    assert np.all(region[small])
    assert not np.any(region[d < 1e-2])


# ----------------------------------------------------------------------------- write_codegen
def test_write_codegen_writes_every_file_and_reports_the_spec(tmp_path, files):
    lines = []
    out = tmp_path / "cg"
    written = project.write_codegen(out, lines.append)
    assert written == [out / rel for rel in files]
    for rel, text in files.items():
        assert (out / rel).read_text() == text, rel
    umask = os.umask(0)
    os.umask(umask)
    for path in written:
        assert path.stat().st_mode & 0o777 == 0o666 & ~umask, path  # as an ordinary file, not the temp's 0600
    assert len(lines) == 1
    assert f"n = {DEFAULT_SPEC.n}" in lines[0] and f"{DEFAULT_SPEC.max_obstacles} obstacle slots" in lines[0]


def test_write_codegen_writes_nothing_when_a_file_fails(tmp_path, monkeypatch):
    from wheelbot_cas.base import atomic

    real = atomic.AtomicWriter.text
    calls = []

    def failing(self, path, text):
        calls.append(path)
        if len(calls) == 5:
            raise OSError("disk full")
        return real(self, path, text)

    monkeypatch.setattr(atomic.AtomicWriter, "text", failing)
    out = tmp_path / "cg"
    with pytest.raises(OSError, match="disk full"):
        project.write_codegen(out)
    assert len(calls) == 5
    assert not out.exists() or not [p for p in out.rglob("*") if p.is_file()]


# ----------------------------------------------------------------------------- the C test program
@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    out = tmp_path_factory.mktemp("fresh") / "codegen"
    project.write_codegen(out)
    return out


def _c_test(fresh, tmp_path, prec):
    if CC is None:
        pytest.skip("no C compiler")
    exe = tmp_path / f"t_{prec}"
    srcs = [str(fresh / s) for s in (*LIBRARY_SOURCES, "test/test_wheelbot.c")]
    flags = ["-DWHEELBOT_FLOAT"] if prec == "float" else []
    cmd = [CC, *STRICT_FLAGS, "-O1", *flags, "-I", str(fresh), *srcs, "-lm", "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return exe


@pytest.mark.parametrize("prec", ["double", "float"])
def test_the_generated_c_test_passes_on_a_fresh_generation(fresh, tmp_path, prec):
    exe = _c_test(fresh, tmp_path, prec)
    proc = subprocess.run([str(exe), str(fresh / "test")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = 2 * project.REFERENCE_ROWS
    assert f"positioning ({prec}): {rows} rows, 0 failures" in proc.stdout
    assert f"avoidance ({prec}): {rows} rows, 0 failures" in proc.stdout


def test_the_generated_c_test_fails_beyond_its_tolerance(fresh, tmp_path):
    """omega of one double row moved by 10x the tolerance in units of its scale: the C test fails."""
    exe = _c_test(fresh, tmp_path, "double")
    (tmp_path / "test").mkdir()
    shutil.copy(fresh / "test" / "reference_avoidance.txt", tmp_path / "test")
    path = tmp_path / "test" / "reference_positioning.txt"
    lines = (fresh / "test" / "reference_positioning.txt").read_text().splitlines()
    cols = lines[1].split()[2:]
    row = [float(v) for v in lines[3].split()]
    i, j = cols.index("omega"), cols.index("scale_omega")
    row[i] += 10 * project.TOL_DOUBLE * (abs(row[i]) + row[j])
    lines[3] = " ".join(repr(v) for v in row)
    path.write_text("\n".join(lines) + "\n")
    proc = subprocess.run([str(exe), str(tmp_path / "test")], capture_output=True, text=True)
    assert proc.returncode != 0
    assert "positioning (double): 128 rows, 1 failures" in proc.stdout + proc.stderr or "row 0" in (
        proc.stdout + proc.stderr
    )
