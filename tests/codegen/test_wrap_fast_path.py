"""The wrap fast path of the generated C (controllers.wrap_fast_path): the rule is found on the
tape, applied to CasADi's text exactly as often, refused when they disagree, and the C equals the
graph on both sides of the seam |a| = WRAP_FAST_BOUND (double 1e-12, like the equivalence tests)."""

import math

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.build import csource
from wheelbot_cas.codegen import controllers, reference
from wheelbot_cas.codegen.harness import controller_library
from wheelbot_cas.codegen.params import positioning_dtype

B = controllers.WRAP_FAST_BOUND


def test_bound_keeps_away_from_the_jump_of_the_wrap():
    assert 0 < B < math.pi - 0.1


def test_each_law_has_one_wrap_on_its_tape_and_in_its_c():
    pos = controllers.positioning_function()
    avo = [controllers.avoidance_function(k=k) for k in range(controllers.DEFAULT_SPEC.max_obstacles + 1)]
    assert controllers.wrap_count(pos) == 1
    assert [controllers.wrap_count(f) for f in avo] == [1] * len(avo)
    files = controllers.controller_files()
    assert files["wheelbot_positioning_graph.c"].count(f"<= WB_C({B!r})") == 1
    assert files["wheelbot_avoidance_graph.c"].count(f"<= WB_C({B!r})") == len(avo)


def test_a_sin_or_cos_with_a_second_use_is_not_a_wrap():
    a = ca.SX.sym("a")
    sa = ca.sin(a)  # one node, used twice
    plain = ca.Function("f", [a], [ca.atan2(ca.sin(a), ca.cos(a))])
    shared = ca.Function("g", [a], [ca.atan2(sa, ca.cos(a)) + sa])
    other = ca.Function("h", [a], [ca.atan2(ca.sin(a), ca.cos(2 * a))])
    assert controllers.wrap_count(plain) == 1
    assert controllers.wrap_count(shared) == 0
    assert controllers.wrap_count(other) == 0


def test_text_and_tape_disagreeing_stops_the_generation():
    a = ca.SX.sym("a")
    sa = ca.sin(a)
    shared = ca.Function("wbt_shared", [a], [ca.atan2(sa, ca.cos(a)) + sa])
    plain = ca.Function("wbt_plain", [a], [ca.atan2(ca.sin(a), ca.cos(a))])
    text = csource.generate(plain)["wbt_plain.c"]
    assert "WB_MATH(fabs)" in controllers.wrap_fast_path(text, [plain])
    with pytest.raises(RuntimeError, match="wrap patterns"):
        controllers.wrap_fast_path(text, [shared])


def test_c_equals_graph_on_both_sides_of_the_seam():
    """Law (9) with the heading error a = α − ψ set to ±B, ±B(1 ± 1e-15), ±B ± 1e-9, ±π, ±(π + 0.05): the C
    takes a on one side and the graph's round trip on the other, and both equal the graph."""
    lib = controller_library("double")
    rng = np.random.default_rng(11)
    s, p = reference.positioning_inputs(rng, 4000)
    offsets = np.array([0.0, 1e-15, -1e-15, 1e-9, -1e-9, 1e-3, -1e-3])
    offsets = np.concatenate([offsets, math.pi - B + np.array([0.0, -1e-9, 0.05])])
    a = np.resize(np.concatenate([B + offsets, -(B + offsets)]), s.shape[0])
    alpha = np.arctan2(p["target_y"] - s[:, 1], p["target_x"] - s[:, 0])
    s[:, 2] = alpha - a
    g = reference.positioning_graph(s, p)
    c, rc = lib.positioning(s, p.astype(positioning_dtype("double")))
    assert np.all(rc == 0)
    e = np.abs(a)
    assert np.any(np.abs(g[:, 2]) <= B) and np.any(np.abs(g[:, 2]) > B)  # both paths were taken
    assert np.any(e > B) and np.any(e <= B)
    err = reference.rel_error(c, g, reference.positioning_scale(s, p))
    assert err.max() <= 1e-12, err.max()


def test_a_register_read_after_the_wrap_stops_the_generation():
    a = ca.SX.sym("a")
    plain = ca.Function("wbt_plain", [a], [ca.atan2(ca.sin(a), ca.cos(a))])
    text = csource.generate(plain)["wbt_plain.c"]
    m = controllers._WRAP_TEXT.search(text)
    reg = m["a"]
    bad = text[: m.end()] + f"  {m['s']}=({m['s']}+{reg});\n" + text[m.end() :]
    with pytest.raises(RuntimeError, match="read after the wrap"):
        controllers.wrap_fast_path(bad, [plain])
