"""The audit's figures (verify/audit.py ``_fig_h``, ``_fig_vdot``, ``_fig_thm2``) drawn, captured and read back.

Issue 17 item 5: the figures of ``symbolic/figures/`` were reached only by the byte-compared audit. Each writer
draws into a matplotlib figure and saves it; the test captures the figure at ``savefig`` and asserts what it
shows: titles, axis labels, one curve per switch order / per χ, the reference lines at χ_b, χ_a and ±π/2, and
data invariants that do not repeat the code — the plotted dh/dχ is the slope of the plotted h (and d²h/dχ² that
of dh/dχ) away from the breakpoints, h is flat outside the band [χ_b, χ_a] = [1, 2] of Table 1; Theorem 2's
picture draws every run of its group, colours the failing runs and marks where they stop.
"""

from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402

from wheelbot_cas.verify import audit  # noqa: E402


@pytest.fixture
def captured(monkeypatch, tmp_path):
    figs = []

    def keep(self, path, **kw):
        figs.append((self, kw))

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    return figs, tmp_path / "f.png"


def _vlines(ax):
    return sorted(
        ln.get_xdata()[0] for ln in ax.get_lines() if len(set(ln.get_xdata())) == 1 and len(ln.get_xdata()) == 2
    )


def test_switch_figure_shows_h_and_its_derivatives_for_n_1_2_3(captured):
    figs, path = captured
    audit._fig_h(None, [], path)
    (fig, kw) = figs[0]
    assert kw == {"dpi": 110}
    axs = fig.get_axes()
    assert [a.get_title() for a in axs] == ["switch h (19)", "first derivative", "second derivative (jumps for n = 1)"]
    assert [a.get_ylabel() for a in axs] == ["h(χ) [-]", "dh/dχ [1/m]", "d²h/dχ² [1/m²]"]
    assert all(a.get_xlabel() == "χ [m]  (χ_b = 1, χ_a = 2 dotted)" for a in axs)
    for a in axs:
        curves = [ln for ln in a.get_lines() if ln.get_label().startswith("n = ")]
        assert [c.get_label() for c in curves] == ["n = 1", "n = 2", "n = 3"]
        assert _vlines(a) == [1.0, 2.0]
        assert [t.get_text() for t in a.get_legend().get_texts()] == ["n = 1", "n = 2", "n = 3"]
    chi = axs[0].get_lines()[0].get_xdata()
    assert chi[0] == 0.8 and chi[-1] == 2.2 and len(chi) == 1401
    for k in range(3):
        h, dh, d2h = (np.asarray(axs[j].get_lines()[k].get_ydata()) for j in range(3))
        away = (np.abs(chi - 1.0) > 0.01) & (np.abs(chi - 2.0) > 0.01)
        slope = np.gradient(h, chi)
        assert np.allclose(slope[away][1:-1], dh[away][1:-1], atol=2e-3 * max(1, np.abs(dh).max()))
        slope2 = np.gradient(dh, chi)
        assert np.allclose(slope2[away][1:-1], d2h[away][1:-1], atol=2e-2 * max(1, np.abs(d2h).max()))
        outside = (chi < 1.0) | (chi > 2.0)
        assert np.all(dh[outside] == 0) and np.ptp(h[chi < 1.0]) == 0 and np.ptp(h[chi > 2.0]) == 0
        assert h[chi < 1.0][0] != h[chi > 2.0][0]  # the switch goes from one value to the other across the band


def test_vdot_figure_shows_three_distances_and_the_half_plane_lines(captured):
    figs, path = captured
    audit._fig_vdot(None, [], path)
    (fig, kw) = figs[0]
    (ax,) = fig.get_axes()
    assert kw == {"dpi": 110}
    assert (ax.get_title(), ax.get_xlabel(), ax.get_ylabel()) == (
        "V̇ > 0 for |e_ψs| > π/2",
        "e_ψs [rad]",
        "V̇ under (22)",
    )
    curves = [ln for ln in ax.get_lines() if ln.get_label().startswith("χ = ")]
    assert [c.get_label() for c in curves] == ["χ = 1.5, θ = π/4", "χ = 2.5, θ = π/4", "χ = 3.5, θ = π/4"]
    e = curves[0].get_xdata()
    assert len(e) == 721 and e[0] == -np.pi and e[-1] == np.pi
    assert _vlines(ax) == [-np.pi / 2, np.pi / 2]
    flat = [ln for ln in ax.get_lines() if len(set(ln.get_ydata())) == 1 and len(ln.get_ydata()) == 2]
    assert [ln.get_ydata()[0] for ln in flat] == [0]  # the zero line
    for c in curves:
        v = np.asarray(c.get_ydata())
        assert np.all(np.isfinite(v))
        assert v.max() > 0 and v.min() < 0  # the figure's point: V̇ changes sign with the heading error
    assert len({tuple(np.round(c.get_ydata(), 12)) for c in curves}) == 3  # three different distances


def _sim(name, obstacles, xs, ys):
    field = SimpleNamespace(chi_a=2.0, chi_b=1.0)
    sc = SimpleNamespace(obstacles=[SimpleNamespace(x=x, y=y) for x, y in obstacles], field=field)
    return SimpleNamespace(scenario=sc, trajectory=SimpleNamespace(x=np.array(xs), y=np.array(ys)))


def test_theorem2_figure_groups_runs_and_marks_the_failing_ones(captured):
    figs, path = captured
    one, two = [(4.0, 4.0)], [(3.0, 3.0), (8.0, 8.0)]
    sims = {
        "thm2-b": _sim("thm2-b", one, [10, 5, 6.5], [10, 5, 6.5]),
        "thm2-a": _sim("thm2-a", one, [10, 1, 0], [0, 1, 0]),
        "thm2-two0": _sim("thm2-two0", two, [11, 0], [11, 0]),
        "fig10": _sim("fig10", one, [1, 2], [1, 2]),  # not a thm2 run: not drawn
    }
    ev = {"hand-picked runs": {"failing_runs": ["thm2-b", "thm2-b"]}}
    audit._fig_thm2(SimpleNamespace(sims=sims), [{"id": "other"}, {"id": "thm2_convergence", "evidence": ev}], path)
    (fig, kw) = figs[0]
    assert kw == {"dpi": 110}
    a1, a2 = fig.get_axes()
    assert a1.get_title() == "Theorem 2, Table 1: one obstacle at (4, 4)"
    assert a2.get_title() == "Theorem 2, Table 1: two obstacles at (3, 3) and (8, 8)"
    for a in (a1, a2):
        assert (a.get_xlabel(), a.get_ylabel()) == ("x [m]", "y [m]") and a.get_aspect() == 1.0
        star = [ln for ln in a.get_lines() if ln.get_marker() == "*"]
        assert len(star) == 1 and list(star[0].get_xdata()) == [0] and star[0].get_label() == "target"
    labels = [ln.get_label() for ln in a1.get_lines()]
    # sorted by name: thm2-a (reaches, grey, labelled as the group's first), thm2-b (fails: coloured, marked)
    assert labels[0] == "reaches the target" and labels[1] == "thm2-b: stops at an equilibrium"
    grey, failing = a1.get_lines()[0], a1.get_lines()[1]
    assert grey.get_color() == "0.65" and failing.get_color() == "C1"
    mark = a1.get_lines()[2]
    assert mark.get_marker() == "x" and (mark.get_xdata()[0], mark.get_ydata()[0]) == (6.5, 6.5)
    assert list(failing.get_xdata()) == [10, 5, 6.5]
    # χ_b solid and χ_a dashed about each obstacle, labelled once per group
    for a, centres in ((a1, one), (a2, two)):
        circles = a.patches
        assert len(circles) == 2 * len(centres)
        assert [(c.center, c.radius, c.get_linestyle()) for c in circles] == [
            (xy, r, ls) for xy in centres for r, ls in ((1.0, "-"), (2.0, "--"))
        ]
        assert [c.get_label() for c in circles[:2]] == [r"$\chi_b$", r"$\chi_a$"]
    drawn = [ln for ln in a2.get_lines() if ln.get_marker() != "*"]
    assert len(drawn) == 1 and drawn[0].get_label() == "reaches the target"
    assert a1.get_legend() is not None and a2.get_legend() is not None


def test_figures_are_the_claims_with_pictures():
    assert audit.FIGURES == {
        "thm2_convergence": audit._fig_thm2,
        "h_smooth_c2": audit._fig_h,
        "eq_vdot_final": audit._fig_vdot,
    }
