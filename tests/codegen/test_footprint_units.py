"""The footprint measurement's own code, without the ARM tools: parsing, call-graph stack, table, digest.

``python -m wheelbot_cas.codegen.footprint`` needs arm-none-eabi-gcc and qemu-system-arm, so its
end-to-end tests are slow and skip without the tools (tests/codegen/test_arm.py). What it does
with the tools' output — the Berkeley size sums, the worst-case stack along the call graph, the
instruction counts of the bench output, the FOOTPRINT.md table and its digest — is plain Python and
is pinned here on synthetic tool output, every expected value computed from the inputs of the test.
"""

import hashlib
import statistics
import subprocess
import sys

import pytest

from wheelbot_cas.codegen import footprint
from wheelbot_cas.codegen.controllers import LIBRARY_SOURCES
from wheelbot_cas.codegen.project import codegen_files

LAWS = ("positioning", "avoidance")


# ----------------------------------------------------------------------------- digest
def test_digest_covers_exactly_what_the_footprint_depends_on():
    files = codegen_files()
    base = footprint.digest_files(files)
    assert len(base) == 64 and int(base, 16) >= 0
    dependent = [*LIBRARY_SOURCES, "wheelbot_status.h", "Makefile", "arm/bench.c", "test/reference_avoidance.txt"]
    for rel in dependent:
        assert rel in files, rel
        changed = {**files, rel: files[rel] + " "}
        assert footprint.digest_files(changed) != base, f"{rel} is measured: a change must change the digest"
    for rel in ("README.md", "example/main.c", "CMakeLists.txt", "test/test_wheelbot.c"):
        assert rel in files, rel
        changed = {**files, rel: files[rel] + " "}
        assert footprint.digest_files(changed) == base, f"{rel} is not measured: it must not change the digest"
    # the order of the mapping does not matter
    assert footprint.digest_files(dict(reversed(list(files.items())))) == base


def test_digest_separates_names_from_contents():
    """Moving text between a file's name and its contents, or between two files, changes the digest."""
    a = footprint.digest_files({"x.h": "ab", "y.h": "c"})
    assert a != footprint.digest_files({"x.h": "a", "y.h": "bc"})
    assert a != footprint.digest_files({"x.ha": "b", "y.h": "c"})
    one = footprint.digest_files({"x.h": "ab"})
    assert one == hashlib.sha256(b"x.h\0ab\0").hexdigest()  # the one-file case of the documented rule


def test_recorded_digest_reads_back_what_render_writes():
    results = _results()
    digest = hashlib.sha256(b"any").hexdigest()
    text = footprint.render(results, digest, "tools 1.0")
    assert footprint.recorded_digest(text) == digest
    assert footprint.recorded_digest(text.replace(footprint.DIGEST_MARK, "other:")) is None
    assert footprint.recorded_digest(f"<!-- {footprint.DIGEST_MARK} {digest[:-1]} -->") is None
    assert "tools 1.0" in text


# ----------------------------------------------------------------------------- tools
def test_missing_tools_lists_the_absent_programs(monkeypatch):
    absent = {"qemu-system-arm", "arm-none-eabi-size"}
    monkeypatch.setattr(footprint.shutil, "which", lambda t: None if t in absent else f"/usr/bin/{t}")
    assert footprint.missing_tools() == [t for t in footprint.TOOLS if t in absent]
    monkeypatch.setattr(footprint.shutil, "which", lambda t: f"/usr/bin/{t}")
    assert footprint.missing_tools() == []


def test_run_returns_stdout_and_raises_with_the_output_on_failure(tmp_path):
    out = footprint._run([sys.executable, "-c", "import os; print(os.getcwd())"], cwd=tmp_path)
    assert out.strip() == str(tmp_path)
    with pytest.raises(RuntimeError) as err:
        footprint._run([sys.executable, "-c", "import sys; print('OUT'); print('ERR', file=sys.stderr); sys.exit(3)"])
    msg = str(err.value)
    assert "failed (3)" in msg and "OUT" in msg and "ERR" in msg and sys.executable in msg


def test_size_sums_text_data_bss_over_the_files(monkeypatch):
    rows = [(100, 7, 3), (2000, 0, 40), (5, 11, 0)]
    text = "   text\t   data\t    bss\t    dec\t    hex\tfilename\n" + "".join(
        f"{t}\t{d}\t{b}\t{t + d + b}\t{t + d + b:x}\tf{i}.o\n" for i, (t, d, b) in enumerate(rows)
    )
    seen = []

    def fake_run(cmd, cwd=None):
        seen.append(cmd)
        return text

    monkeypatch.setattr(footprint, "_run", fake_run)
    got = footprint._size(["a.o", "b.o", "c.o"])
    assert got == tuple(sum(r[i] for r in rows) for i in range(3))
    assert seen == [["arm-none-eabi-size", "a.o", "b.o", "c.o"]]


def test_versions_are_the_first_lines_of_both_tools(monkeypatch):
    answers = {"arm-none-eabi-gcc": "gcc 12.2\nCopyright\n", "qemu-system-arm": "QEMU 7.2\nCopyright\n"}
    monkeypatch.setattr(footprint, "_run", lambda cmd, cwd=None: answers[cmd[0]])
    assert footprint._versions() == "gcc 12.2; QEMU 7.2"


# ----------------------------------------------------------------------------- static stack
def _node(name, size, kind="static"):
    return f'node: {{ title: "{name}" label: "{name}\\nf.c:1:1\\n{size} bytes ({kind})" }}\n'


def _edge(a, b):
    return f'edge: {{ sourcename: "{a}" targetname: "{b}" label: "f.c:2:3" }}\n'


def test_static_stack_takes_the_deepest_path_not_the_sum(tmp_path):
    ci1, ci2 = tmp_path / "a.ci", tmp_path / "b.ci"
    ci1.write_text(_node("step", 40) + _node("check", 24) + _node("leaf", 8) + _edge("step", "check"))
    # the second file adds a deeper branch and a callee without a node (libm)
    ci2.write_text(_node("deep", 100) + _edge("step", "deep") + _edge("check", "leaf") + _edge("deep", "sinf"))
    st = footprint.static_stack([ci1, ci2])
    assert st["leaf"] == (8, True, [])
    assert st["check"] == (24 + 8, True, [])
    assert st["deep"] == (100, True, ["sinf"])
    assert st["step"] == (40 + max(24 + 8, 100), True, ["sinf"])


def test_static_stack_resolves_the_indirect_call_to_every_graph_function(tmp_path):
    ci = tmp_path / "a.ci"
    ci.write_text(
        _node("wheelbot_avoidance_step", 16)
        + _node("wheelbot_avoidance_graph_k0_direct", 10)
        + _node("wheelbot_avoidance_graph_k12_direct", 300)
        + _node("wheelbot_avoidance_graph_kx_direct", 5000)  # not a k-obstacle law: not a target of the indirect call
        + _node("wheelbot_avoidance_graph_k3_helper", 7000)
        + _node("wheelbot_avoidance_graph_k3", 6000)  # the public NULL-tolerant entry: the wrapper calls _direct
        + _edge("wheelbot_avoidance_step", "__indirect_call")
        + _edge("wheelbot_avoidance_graph_k12_direct", "expf")
        + _edge("wheelbot_avoidance_graph_k12_direct", "expf")
        + _edge("wheelbot_avoidance_graph_k0_direct", "atan2f")
    )
    size, bounded, ext = footprint.static_stack([ci])["wheelbot_avoidance_step"]
    assert size == 16 + 300
    assert bounded
    assert ext == ["atan2f", "expf"]  # sorted, each once


@pytest.mark.parametrize(
    ("kind", "bounded"), [("static", True), ("dynamic,bounded", True), ("dynamic", False), ("bounded", False)]
)
def test_static_stack_is_bounded_only_for_static_frames(tmp_path, kind, bounded):
    ci = tmp_path / "a.ci"
    ci.write_text(
        _node("top", 8) + _node("mid", 16, kind) + _node("leaf", 4) + _edge("top", "mid") + _edge("mid", "leaf")
    )
    st = footprint.static_stack([ci])
    assert st["top"] == (8 + 16 + 4, bounded, [])
    assert st["mid"][1] is bounded
    assert st["leaf"] == (4, True, [])


def test_static_stack_of_a_cycle_is_unbounded(tmp_path):
    ci = tmp_path / "a.ci"
    ci.write_text(_node("a", 8) + _node("b", 16) + _edge("a", "b") + _edge("b", "a"))
    size, bounded, _ = footprint.static_stack([ci])["a"]
    assert not bounded
    assert size == 8 + 16  # the frames once; the recursion's depth is what is unknown


# ----------------------------------------------------------------------------- bench output
def _bench_text(rows, reps=10, calib=400000, ticks=800000, done=True):
    lines = [f"wheelbot-bench reps {reps} calibration instructions {calib} ticks {ticks}"]
    lines += [f"row {law} {i} k {k} rc {rc} ticks {t} base {b} stack {s}" for law, i, k, rc, t, b, s in rows]
    if done:
        lines.append("done")
    return "\n".join(lines) + "\n"


def test_bench_counts_instructions_per_call_and_the_stack_high_water_mark(monkeypatch, tmp_path):
    reps, calib, ticks = 10, 400000, 800000
    per_tick = calib / ticks
    rows = [
        ("positioning", 0, -1, 0, 1500, 500, 120),
        ("positioning", 1, -1, 0, 2500, 500, 200),
        ("avoidance", 0, 0, 0, 9000, 1000, 300),
        ("avoidance", 1, 2, 0, 20000, 1000, 500),
        ("avoidance", 1, 4, 0, 40000, 1000, 900),  # row 1 again, all obstacles near: only in the k = 4 list
    ]
    seen = {}

    def fake_run(cmd, cwd=None):
        seen["cmd"], seen["cwd"] = cmd, cwd
        return _bench_text(rows, reps, calib, ticks)

    monkeypatch.setattr(footprint, "_run", fake_run)
    res = footprint._bench(tmp_path / "bench.elf", tmp_path)
    assert seen["cmd"] == [*footprint.QEMU, str(tmp_path / "bench.elf")] and seen["cwd"] == tmp_path

    def n(r):
        return (r[4] - r[5]) * per_tick / reps

    assert res["positioning"] == [n(rows[0]), n(rows[1])]
    assert res["avoidance"] == [n(rows[2]), n(rows[3])]
    assert res["avoidance k=0"] == [n(rows[2])]
    assert res["avoidance k=2"] == [n(rows[3])]
    assert res["avoidance k=4"] == [n(rows[4])]
    assert not any(k.startswith("positioning k=") for k in res)
    assert res["_stack"] == {"positioning": 200, "avoidance": 900}


@pytest.mark.parametrize(
    "text",
    [
        _bench_text([("positioning", 0, -1, 0, 10, 1, 4)], done=False),
        "row positioning 0 k -1 rc 0 ticks 10 base 1 stack 4\ndone\n",  # no calibration line
    ],
)
def test_bench_refuses_incomplete_output(monkeypatch, tmp_path, text):
    monkeypatch.setattr(footprint, "_run", lambda cmd, cwd=None: text)
    with pytest.raises(RuntimeError, match="unexpected bench output"):
        footprint._bench(tmp_path / "bench.elf", tmp_path)


@pytest.mark.parametrize("rc", [-1, 1, -2])
def test_bench_refuses_a_reference_row_with_an_error_code(monkeypatch, tmp_path, rc):
    text = _bench_text([("positioning", 0, -1, 0, 10, 1, 4), ("avoidance", 3, 1, rc, 10, 1, 4)])
    monkeypatch.setattr(footprint, "_run", lambda cmd, cwd=None: text)
    with pytest.raises(RuntimeError, match=f"returned {rc}"):
        footprint._bench(tmp_path / "bench.elf", tmp_path)


# ----------------------------------------------------------------------------- measure (tools faked)
def test_measure_assembles_each_variant_from_its_own_build(monkeypatch, tmp_path):
    src = tmp_path / "codegen"
    (src / "build").mkdir(parents=True)
    (src / "Makefile").write_text("x")
    (src / "build" / "stale").write_text("must not be copied")
    made = []

    def size_of(path):
        # a distinct (text, data, bss) per file, from its path
        h = int(hashlib.sha256(str(path).split("/codegen/")[1].encode()).hexdigest()[:6], 16)
        return h % 5000, h % 97, h % 31

    def fake_run(cmd, cwd=None):
        if cmd[0] == "make":
            work = cmd[2]
            made.append(cmd)
            assert not (footprint.Path(work) / "build" / "stale").exists()
            return ""
        if cmd[0] == "arm-none-eabi-nm":
            # the double build's probes pull in soft-double routines, the float ones not
            return "T main\nT __aeabi_dmul\nT __aeabi_f2d\nT __muldf3\nT foo\n" if "/double/" in cmd[1] else "T main\n"
        raise AssertionError(cmd)

    def fake_size(paths):
        sizes = [size_of(p) for p in paths]
        return tuple(sum(s[i] for s in sizes) for i in range(3))

    def rel(path):
        return str(path).split("/codegen/", 1)[1]

    def fake_stack(ci_files):
        d = rel(ci_files[0].parent)
        assert [rel(c) for c in ci_files] == [f"{d}/wheelbot_avoidance.ci", f"{d}/wheelbot_positioning.ci"]
        return {f"wheelbot_{law}_step": (len(d) + i, i == 0, [d]) for i, law in enumerate(LAWS)} | {"other": (1, 1, [])}

    def fake_bench(elf, cwd):
        assert str(cwd).endswith("/codegen")
        v = len(rel(elf))
        return {"positioning": [v], "avoidance": [2 * v], "avoidance k=0": [3 * v], "_stack": {"positioning": 5 * v}}

    monkeypatch.setattr(footprint, "_run", fake_run)
    monkeypatch.setattr(footprint, "_size", fake_size)
    monkeypatch.setattr(footprint, "static_stack", fake_stack)
    monkeypatch.setattr(footprint, "_bench", fake_bench)
    real_glob = footprint.Path.glob

    def glob(self, pattern):  # the .ci files of a variant's folder (make writes them; here nothing does)
        if pattern == "wheelbot_*.ci":
            return iter([self / "wheelbot_positioning.ci", self / "wheelbot_avoidance.ci"])
        return real_glob(self, pattern)

    monkeypatch.setattr(footprint.Path, "glob", glob)
    res = footprint.measure(src, jobs=3)
    assert len(made) == 1 and made[0][3:] == ["-j3", "arm"]
    assert sorted(res) == sorted((c, o, p) for _l, c, p in footprint.TARGETS for o in footprint.OPTS)
    for (cpu, opt, prec), v in res.items():
        d = f"build/arm/{cpu}-{opt}/{prec}"
        for law in LAWS:
            a, b = size_of(f"/codegen/{d}/wheelbot_{law}.o"), size_of(f"/codegen/{d}/wheelbot_{law}_graph.o")
            assert v.objects[law] == tuple(x + y for x, y in zip(a, b, strict=True))
        base = size_of(f"/codegen/{d}/probe0.elf")
        for i, law in ((1, "positioning"), (2, "avoidance")):
            full = size_of(f"/codegen/{d}/probe{i}.elf")
            assert v.linked[law] == tuple(x - y for x, y in zip(full, base, strict=True))
        assert v.stack_static == {law: (len(d) + i, i == 0, [d]) for i, law in enumerate(LAWS)}
        n = len(f"{d}/arm/bench.elf")
        assert v.instructions == {"positioning": [n], "avoidance": [2 * n], "avoidance k=0": [3 * n]}
        assert v.stack_measured == {"positioning": 5 * n}
        want = ["__aeabi_dmul", "__aeabi_f2d", "__muldf3"] if prec == "double" else []
        assert v.double_runtime == want


# ----------------------------------------------------------------------------- render
def _variant(seed):
    """A Variant whose every figure is distinct and derived from ``seed``."""
    v = footprint.Variant()
    for j, law in enumerate(LAWS):
        b = 1000 * seed + 100 * j
        v.objects[law] = (b + 1, b + 2, b + 3)
        v.linked[law] = (b + 11, b + 12, b + 13)
        v.stack_static[law] = (b + 21, (seed + j) % 3 != 0, [f"ext{seed % 2}", f"lib{j}"])
        v.stack_measured[law] = b + 31
    v.instructions = {
        "positioning": [10.0 * seed + 1, 10.0 * seed + 3.6],
        "avoidance": [20.0 * seed + 2, 20.0 * seed + 9.4, 20.0 * seed + 4],
        "avoidance k=0": [5.0 * seed + 1.2],
        "avoidance k=2": [7.0 * seed + 1.2, 7.0 * seed + 2.8],
    }
    v.double_runtime = [] if seed % 4 == 0 else ["__aeabi_dmul"]
    return v


def _results(clean_m4f_float=True):
    res = {}
    for t, (_label, cpu, prec) in enumerate(footprint.TARGETS):
        for o, opt in enumerate(footprint.OPTS):
            seed = 1 + t + 4 * o
            v = _variant(seed)
            if cpu == "m4f" and prec == "float":
                v.double_runtime = [] if clean_m4f_float else ["__aeabi_d2f"]
            res[cpu, opt, prec] = v
    return res


def _cells(text, opt, row):
    section = text.split(f"## `-{opt}`")[1].split("## `-")[0]
    hits = [ln for ln in section.splitlines() if ln.startswith(f"| {row} |")]
    assert len(hits) == 1, (opt, row)
    return [c.strip() for c in hits[0].strip("|").split("|")[1:]]


def test_render_puts_every_figure_in_its_column():
    results = _results()
    text = footprint.render(results, "0" * 64, "v")
    for opt in footprint.OPTS:
        header = [c.strip() for c in text.split(f"## `-{opt}`")[1].splitlines()[2].strip("|").split("|")]
        assert header[1:] == [label for label, _c, _p in footprint.TARGETS]
        for law, name in (("positioning", "law (9) positioning"), ("avoidance", "law (22) avoidance")):
            vs = [results[c, opt, p] for _l, c, p in footprint.TARGETS]
            assert _cells(text, opt, f"{name}: flash, objects [B]") == [
                str(v.objects[law][0] + v.objects[law][1]) for v in vs
            ]
            assert _cells(text, opt, f"{name}: flash, linked with libm [B]") == [
                str(v.linked[law][0] + v.linked[law][1]) for v in vs
            ]
            assert _cells(text, opt, f"{name}: RAM, objects / linked [B]") == [
                f"{v.objects[law][1] + v.objects[law][2]} / {v.linked[law][1] + v.linked[law][2]}" for v in vs
            ]
            stat = _cells(text, opt, f"{name}: stack, static (library) [B]")
            for cell, v in zip(stat, vs, strict=True):
                size, bounded, _ = v.stack_static[law]
                assert cell == (str(size) if bounded else f"{size} (unbounded)")
            assert _cells(text, opt, f"{name}: stack, measured [B]") == [str(v.stack_measured[law]) for v in vs]
            mean = _cells(text, opt, f"{name}: instructions/call, mean (max) over the rows")
            for cell, v in zip(mean, vs, strict=True):
                xs = v.instructions[law]
                assert cell == f"{round(statistics.fmean(xs))} ({round(max(xs))})"
            ratio = _cells(text, opt, f"{name}: M4F double / M4F float, instructions")
            f, d = vs[0].instructions[law], vs[1].instructions[law]
            assert ratio == ["", f"{statistics.fmean(d) / statistics.fmean(f):.1f}×", "", ""]
        for k in (0, 2):
            cells = _cells(text, opt, f"law (22) avoidance: … with {k} obstacle(s) near")
            vs = [results[c, opt, p] for _l, c, p in footprint.TARGETS]
            assert cells == [
                f"{round(statistics.fmean(v.instructions[f'avoidance k={k}']))} "
                f"({round(max(v.instructions[f'avoidance k={k}']))})"
                for v in vs
            ]
        assert "… with 1 obstacle(s) near" not in text
        # the rows of the section, in order: per-k rows only under the avoidance law
        section = text.split(f"## `-{opt}`")[1].split("## `-")[0]
        labels = [ln.split(" | ")[0].lstrip("| ") for ln in section.splitlines()[4:] if ln.startswith("| law")]
        per_law = [
            "flash, objects [B]",
            "flash, linked with libm [B]",
            "RAM, objects / linked [B]",
            "stack, static (library) [B]",
            "stack, measured [B]",
            "instructions/call, mean (max) over the rows",
        ]
        assert labels == [
            *(f"law (9) positioning: {r}" for r in per_law),
            "law (9) positioning: M4F double / M4F float, instructions",
            *(f"law (22) avoidance: {r}" for r in per_law),
            "law (22) avoidance: … with 0 obstacle(s) near",
            "law (22) avoidance: … with 2 obstacle(s) near",
            "law (22) avoidance: M4F double / M4F float, instructions",
        ]
    ext = sorted({e for v in results.values() for law in LAWS for e in v.stack_static[law][2]})
    assert (
        "External callees of the step functions (not in the static stack figure): "
        + ", ".join(f"`{e}`" for e in ext)
        + "."
        in text
    )
    assert text.endswith(f"<!-- {footprint.DIGEST_MARK} {'0' * 64} -->\n")


def test_render_says_present_when_an_m4f_float_firmware_links_double_routines():
    clean = footprint.render(_results(True), "0" * 64, "v")
    dirty = footprint.render(_results(False), "0" * 64, "v")
    assert "Double-precision run-time routines in the linked M4F float firmware: none" in clean
    assert "Double-precision run-time routines in the linked M4F float firmware: PRESENT" in dirty
    # only one of the two optimisation levels dirty is PRESENT as well
    one = _results(True)
    one["m4f", "O2", "float"].double_runtime = ["__aeabi_dadd"]
    assert "firmware: PRESENT" in footprint.render(one, "0" * 64, "v")


def test_fmt_n_groups_thousands_with_a_space_and_rounds():
    assert footprint._fmt_n(1234567.4) == "1 234 567"
    assert footprint._fmt_n(999.5) == f"{round(999.5):,}".replace(",", " ")
    assert footprint._fmt_n(12.6) == "13"


# ----------------------------------------------------------------------------- main
def test_main_without_the_tools_exits_3_naming_them_and_writes_nothing(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(footprint, "missing_tools", lambda: ["qemu-system-arm", "make"])
    out = tmp_path / "F.md"
    assert footprint.main(["--codegen", str(tmp_path), "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert "qemu-system-arm, make" in err and "apt-get install" in err
    assert not out.exists()


def test_main_writes_the_table_with_the_digest_of_the_folder(monkeypatch, tmp_path, capsys):
    cg = tmp_path / "cg"
    files = {"wheelbot_status.h": "h", "Makefile": "m", "README.md": "r", "arm/bench.c": "b"}
    for rel, text in files.items():
        (cg / rel).parent.mkdir(parents=True, exist_ok=True)
        (cg / rel).write_text(text)
    (cg / "build").mkdir()
    (cg / "build" / "x.h").write_text("a build product: not measured")
    seen = {}

    def fake_measure(codegen, jobs):
        seen["args"] = (codegen, jobs)
        return _results()

    monkeypatch.setattr(footprint, "missing_tools", lambda: [])
    monkeypatch.setattr(footprint, "measure", fake_measure)
    monkeypatch.setattr(footprint, "_versions", lambda: "gcc X; qemu Y")
    assert footprint.main(["--codegen", str(cg), "-j", "2"]) == 0
    assert seen["args"] == (cg, 2)
    text = (cg / "FOOTPRINT.md").read_text()
    assert footprint.recorded_digest(text) == footprint.digest_files(files)
    assert text == footprint.render(_results(), footprint.digest_files(files), "gcc X; qemu Y")
    assert str(cg / "FOOTPRINT.md") in capsys.readouterr().out
    # without --codegen: the folder codegen/ of the working directory
    (cg / "FOOTPRINT.md").unlink()
    monkeypatch.chdir(tmp_path)
    cg.rename(tmp_path / "codegen")
    assert footprint.main([]) == 0
    assert (tmp_path / "codegen" / "FOOTPRINT.md").read_text() == text
    (tmp_path / "codegen").rename(cg)
    other = tmp_path / "elsewhere.md"
    assert footprint.main(["--codegen", str(cg), "--out", str(other)]) == 0
    assert seen["args"] == (cg, 4)  # the documented default -j
    assert other.read_text() == text


def test_module_runs_as_a_program():
    proc = subprocess.run(
        [sys.executable, "-m", "wheelbot_cas.codegen.footprint", "--help"], capture_output=True, text=True
    )
    assert proc.returncode == 0 and "--codegen" in proc.stdout
    assert " ".join(footprint.__doc__.splitlines()[0].split()) in " ".join(proc.stdout.split())


def test_render_writes_well_formed_markdown_tables():
    """Every table: a header, the separator with one right-aligned column per target, rows of as many cells."""
    text = footprint.render(_results(), "0" * 64, "v")
    n = len(footprint.TARGETS)
    for opt in footprint.OPTS:
        table = text.split(f"## `-{opt}`\n\n")[1].split("\n\n")[0].splitlines()
        assert table[0] == "| | " + " | ".join(label for label, _c, _p in footprint.TARGETS) + " |"
        assert table[1] == "|---|" + "---:|" * n
        body = table[2:]
        assert body and all(ln.startswith("| ") and ln.endswith(" |") for ln in body), body
        assert all(ln.count("|") == n + 2 for ln in body)
