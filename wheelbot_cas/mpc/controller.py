"""The receding-horizon controller of ``law = "mpc"``: one OCP solve per control update.

:class:`MPCController` holds the solvers of :func:`wheelbot_cas.mpc.solvers.build_nlp` for one
scenario, calls them on numpy arrays bound once, warm-starts each solve from the previous plan
(and its multipliers) shifted by one interval, and falls back to that shifted plan — a safe stop
v = 0 when no plan is left — when a solve fails. With the real-time iteration (``solver = "rti"``)
a failed cold solve still gives the next QP its linearisation point (its last iterate), so the RTI
does not depend on a converged first NLP solve. The closed loop around it is
:func:`wheelbot_cas.mpc.closed_loop.simulate_mpc`.
"""

from __future__ import annotations

import dataclasses
import math
import time

import casadi as ca
import numpy as np

from wheelbot_cas.config.mpc_settings import MPCSettings
from wheelbot_cas.config.scenario import Scenario, ScenarioError
from wheelbot_cas.mpc.ocp import as_slice, prediction_step, shift_g_indices, shift_w_indices, splice_indices
from wheelbot_cas.mpc.solvers import build_nlp

#: Status recorded when the solver raised instead of returning.
STATUS_EXCEPTION = "exception"
#: Status recorded when a solve took longer than ``[mpc] max_solve_time`` (counted as failed; only
#: with a limit set: by default none, and the wall clock never changes a trajectory).
STATUS_SOLVE_LIMIT = "max_solve_time"


def _over_time(seconds: float, settings: MPCSettings) -> bool:
    """Whether a solve of ``seconds`` (wall clock) exceeded ``[mpc] max_solve_time`` (False without a limit)."""
    return 0 < settings.max_solve_time < seconds


class _BufferedCall:
    """A solver ``Function`` called on numpy arrays bound once (CasADi ``Function.buffer``).

    The inputs are copied into arrays the Function reads in place, and its outputs are
    written into arrays of ours, so a call converts no ``DM``: with the keyword call
    ``solver(x0=..., ...)`` the conversions of 8 inputs and 3 outputs cost ~0.4 ms per
    solve, a third of a warm fatrop solve (README, "MPC"). ``fixed`` inputs (the bounds)
    are set once; inputs not passed to a call are zero (the multipliers of a cold start).
    """

    def __init__(self, solver: ca.Function, fixed: dict[str, np.ndarray]):
        self._buffer, self._eval = solver.buffer()
        self._args = {solver.name_in(i): np.zeros(solver.nnz_in(i)) for i in range(solver.n_in())}
        self._res = {solver.name_out(i): np.zeros(solver.nnz_out(i)) for i in range(solver.n_out())}
        self._fixed = set(fixed)
        self._totals: dict = {}
        self._t_wall = 0.0
        for name, value in fixed.items():
            self._args[name][:] = value
        for i, arr in enumerate(self._args.values()):
            self._buffer.set_arg(i, memoryview(arr))
        for i, arr in enumerate(self._res.values()):
            self._buffer.set_res(i, memoryview(arr))

    def __call__(self, **inputs: np.ndarray) -> dict[str, np.ndarray]:
        """Evaluate with ``inputs`` (the others: fixed or zero); returns copies of the outputs."""
        for name, arr in self._args.items():
            if name in inputs:
                arr[:] = inputs[name]
            elif name not in self._fixed:
                arr[:] = 0.0
        t0 = time.perf_counter()
        self._eval()
        self._t_wall = time.perf_counter() - t0
        return {name: arr.copy() for name, arr in self._res.items()}

    def stats(self) -> dict:
        """The solver's ``stats()`` of the last call, as the keyword call would report them.

        The buffer has its own solver memory, whose ``n_call_*``, ``t_wall_*`` and
        ``t_proc_*`` counters add up over the calls and whose ``t_wall_total`` stays 0:
        the counters are returned as differences to the previous call, ``t_wall_total``
        as the wall time of the evaluation. (With compiled functions CasADi keeps the
        counters with the solver, so a call of it by another path in between is counted in.)
        """
        st = self._buffer.stats()
        totals = {k: v for k, v in st.items() if k.startswith(("n_call_", "t_wall_", "t_proc_"))}
        st.update({k: v - self._totals.get(k, 0) for k, v in totals.items()})
        self._totals = totals
        st["t_wall_total"] = self._t_wall
        return st


class MPCController:
    """Receding-horizon controller for one scenario (law ``mpc``).

    Call :meth:`update` with the measured state and the input applied before; it solves
    the OCP, and returns the first input of the plan. A failed or non-converged solve
    (or an exception) is counted; the previous plan, shifted, is applied instead, or
    v = 0 (safe stop) when no plan is left. The RTI then linearises at the failed cold solve's
    last iterate (:meth:`_rti_start`) instead of solving cold again at the next update; the NLP
    solvers start their next cold solve from it (:meth:`_cold_start`).
    """

    def __init__(self, scenario: Scenario, settings: MPCSettings | None = None):
        if scenario.law != "mpc":
            raise ScenarioError("law", f"must be 'mpc' for the MPC controller, got {scenario.law!r}", scenario.source)
        if settings is not None and settings != scenario.mpc:  # re-validated with them (mpc.Ts vs sim.dt)
            scenario = dataclasses.replace(scenario, mpc=settings)
        s = scenario.mpc
        self.scenario, self.settings = scenario, s
        m = len(scenario.obstacles)
        self.nlp = build_nlp(s, scenario.field.n, m)
        lay = self.nlp.layout
        self._fixed = self._fixed_params(scenario, s)
        self.lbw = np.full(lay.n_w, -np.inf)
        self.ubw = np.full(lay.n_w, np.inf)
        for k in range(s.N):
            self.lbw[lay.v(k)] = [-scenario.robot.u_max, -scenario.robot.omega_max]
            self.ubw[lay.v(k)] = [scenario.robot.u_max, scenario.robot.omega_max]
        for k in range(s.N + 1):
            self.lbw[lay.s(k)] = 0.0
        self.ubw[lay.s(0)] = 0.0  # node 0 has no obstacle constraint
        bounds = {"lbx": self.lbw, "ubx": self.ubw, "lbg": self.nlp.lbg, "ubg": self.nlp.ubg}
        self._calls = {
            "cold": _BufferedCall(self.nlp.solver, bounds),
            "warm": _BufferedCall(self.nlp.warm_solver, bounds),
        }
        self._w_src = shift_w_indices(lay)
        # the shift's gather and the per-update index sets, computed once (were ~20 µs of every update)
        self._w_take, self._w_zero = np.maximum(self._w_src, 0), np.flatnonzero(self._w_src < 0)
        self._i_q0, self._i_v0 = as_slice(lay.q(0)), as_slice(lay.v(0))
        self._i_qN, self._i_vN1, self._i_xN = as_slice(lay.q(s.N)), as_slice(lay.v(s.N - 1)), as_slice(lay.x(s.N))
        # the prediction of the shifted plan's last state, evaluated in place (a keyword call with its
        # DM conversions took ~40 µs of every update)
        predict = prediction_step(s.substeps)
        self._predict_io = (np.zeros(3), np.zeros(2), np.zeros(3))
        self._predict_Ts = np.array([s.Ts])  # kept alive: the buffer reads its arrays in place
        self._predict_buffer, self._predict = predict.buffer()
        for i, arr in enumerate((*self._predict_io[:2], self._predict_Ts)):
            self._predict_buffer.set_arg(i, memoryview(arr))
        self._predict_buffer.set_res(0, memoryview(self._predict_io[2]))
        self._g_src = shift_g_indices(lay)
        self._splices: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # linearisation = "spliced": node -> maps
        self.last_stats: dict = {}  # the solver's stats() of the last solve
        self._plan: np.ndarray | None = None  # decision vector valid at the *current* update
        self._lam: tuple[np.ndarray, np.ndarray] | None = None
        self._plan_age = 0
        self._prepared = False  # RTI: a QP is prepared around the shifted plan
        self._restart: np.ndarray | None = None  # the next cold solve's guess (a failed cold solve's iterate)
        self.last_feedback_time = 0.0
        self.last_sqp_iterations = 0  # RTI: SQP iterations of the last update (QPs solved)
        self._trial_qps = 0  # RTI "spliced": QPs of the last preparation's choice of its linearisation point
        self._unshifted: tuple[np.ndarray, np.ndarray] | None = None  # RTI "residual": this update's plan, unshifted
        self.last_unshifted = False  # RTI "residual": the last preparation linearised at the unshifted plan
        self.last_cold = True

    @staticmethod
    def _fixed_params(sc: Scenario, s: MPCSettings) -> np.ndarray:
        m = len(sc.obstacles)
        obstacles = np.array([[o.x for o in sc.obstacles], [o.y for o in sc.obstacles]]).reshape(2, m)
        nan_free = lambda x: 0.0 if np.isnan(x) else x  # noqa: E731  (unused field entries: no obstacles)
        return np.concatenate(
            [
                np.asarray(sc.target, float),
                np.ravel(obstacles, order="F"),
                [nan_free(o.beta) for o in sc.obstacles],
                [nan_free(o.delta) for o in sc.obstacles],
                [nan_free(sc.field.chi_a), nan_free(sc.field.chi_b), nan_free(sc.field.chi_b) + s.margin],
                [sc.robot.u_max, sc.robot.omega_max],
            ]
        )

    def params(self, q: np.ndarray, v_prev: np.ndarray) -> np.ndarray:
        """The NLP parameter vector for state ``q`` and previous input ``v_prev``."""
        f = self._fixed
        return np.concatenate([q, f[:2], v_prev, f[2:]])

    def cold_guess(self, q: np.ndarray) -> np.ndarray:
        """The state held over the horizon, zero inputs, zero slacks (feasible outside the margin)."""
        lay = self.nlp.layout
        w = np.zeros(lay.n_w)
        for k in range(lay.N + 1):
            w[lay.q(k)] = q
        return w

    def shift(self, w: np.ndarray) -> np.ndarray:
        """Plan ``w`` moved one interval on: drop the first stage, repeat the last input.

        The appended last state is the prediction of the repeated input.
        """
        out = w[self._w_take]
        out[self._w_zero] = 0.0
        q_in, v_in, q_next = self._predict_io
        q_in[:] = w[self._i_qN]
        v_in[:] = w[self._i_vN1]
        self._predict()
        out[self._i_xN] = np.concatenate([q_next, v_in])
        return out

    def shift_multipliers_x(self, lam: np.ndarray) -> np.ndarray:
        """Bound multipliers moved one interval on (the index map of :meth:`shift`)."""
        src = self._w_src.copy()
        lay = self.nlp.layout
        src[lay.x(lay.N)] = lay.x(lay.N)
        return lam[src]

    def shift_multipliers_g(self, lam: np.ndarray) -> np.ndarray:
        """Constraint multipliers moved one interval on, stage by stage (last stage repeated)."""
        return lam[self._g_src]

    def solve(self, w0: np.ndarray, p: np.ndarray, lam_x0=None, lam_g0=None):
        """One NLP solve; returns (w, lam_x, lam_g, success, status, iterations)."""
        if lam_x0 is None:
            call = self._calls["cold"]
            res = call(x0=w0, p=p)
        else:
            call = self._calls["warm"]
            res = call(x0=w0, p=p, lam_x0=lam_x0, lam_g0=lam_g0)
        self.last_stats = call.stats()
        read = self.nlp.record.read(self.last_stats)
        w = res["x"]
        success = read.success and bool(np.all(np.isfinite(w)))
        return w, res["lam_x"], res["lam_g"], success, read.status, read.iterations

    def update(self, q: np.ndarray, v_prev: np.ndarray) -> tuple[np.ndarray, bool, str, int, float]:
        """Solve at state ``q``; returns (v, success, status, iterations, solve wall time [s]).

        The wall time is the whole update (with the RTI: feedback and the next preparation);
        :attr:`last_feedback_time` is the part after the state was known (the latency), and
        :attr:`last_cold` says whether this was a cold solve (no prepared plan).
        """
        s = self.settings
        q = np.asarray(q, float)
        if self.nlp.rti is not None and self._prepared:
            return self._rti_update(q, np.asarray(v_prev, float))
        warm = s.warm_start and self._plan is not None
        self.last_cold = not warm
        w0 = self._plan.copy() if warm else self._cold_start(q)
        if warm:
            w0[self.nlp.layout.q(0)] = q
        lam = self._lam if (warm and s.warm_duals and self._lam is not None) else (None, None)
        t0 = time.perf_counter()
        try:
            w, lam_x, lam_g, success, status, iters = self.solve(w0, self.params(q, v_prev), *lam)
        except RuntimeError:
            w, lam_x, lam_g, success, status, iters = None, None, None, False, STATUS_EXCEPTION, -1
        elapsed = time.perf_counter() - t0
        if success and _over_time(elapsed, s):
            success, status = False, STATUS_SOLVE_LIMIT
        if success:
            self._plan_age = 0
            v = w[self._i_v0].copy()
            self._plan = self.shift(w)
            self._lam = (self.shift_multipliers_x(lam_x), self.shift_multipliers_g(lam_g))
        else:
            v = self._fallback()
            if self._plan is None and self.nlp.rti is not None:
                self._rti_start(q, w, lam_g)
            elif self._plan is None and not warm and w is not None and np.all(np.isfinite(w)):
                self._restart = w.copy()
        self.last_feedback_time = elapsed
        if self.nlp.rti is not None:
            elapsed += self._rti_prepare(v)
        return v, success, status, iters, elapsed

    def _cold_start(self, q: np.ndarray) -> np.ndarray:
        """Initial guess of a cold solve: a failed cold solve's last iterate (once), else :meth:`cold_guess`.

        A cold solve that stopped at ``max_iter`` (IPOPT needs 103 iterations from the held state on
        ``compare --suite random``'s case r007, ``max_iter`` is 100) goes on from where it stopped at
        the next update instead of starting over from the same guess and failing the same way.
        """
        w, self._restart = self._restart, None
        if w is None:
            return self.cold_guess(q)
        w[self.nlp.layout.q(0)] = q
        return w

    def _rti_start(self, q: np.ndarray, w: np.ndarray | None, lam_g: np.ndarray | None) -> None:
        """After a failed cold solve with no plan left: linearise the next RTI at its last iterate.

        An RTI needs a linearisation point, not a converged NLP (acados' RTI starts from a guess):
        the cold solve's last iterate ``w`` with its multipliers ``lam_g``, or, when it has none
        or a non-finite one (an exception), :meth:`cold_guess` with zero multipliers. The point is
        not shifted (the safe stop v = 0 was applied, so the next state is about ``q``) and is no
        plan: none of its inputs is ever applied (``_plan_age`` at its limit, so a failed first QP
        stops safely and the next update solves cold again). Without this every update re-tried
        the cold solve, and a start it cannot solve within ``max_iter`` never moved the robot.
        """
        lay = self.nlp.layout
        finite = w is not None and lam_g is not None and bool(np.all(np.isfinite(w)) and np.all(np.isfinite(lam_g)))
        self._plan = w.copy() if finite else self.cold_guess(q)
        self._plan[lay.q(0)] = q
        self._lam = (np.zeros(lay.n_w), lam_g.copy() if finite else np.zeros(lay.n_g))
        self._plan_age = lay.N - 1

    def _fallback(self) -> np.ndarray:
        """The input after a failed solve: the shifted previous plan, or v = 0 when none is left."""
        lay = self.nlp.layout
        if self._plan is not None and self._plan_age < lay.N - 1:
            self._plan_age += 1
            v = self._plan[self._i_v0].copy()
            self._plan = self.shift(self._plan)
            if self.nlp.rti is not None and self._lam is not None:  # the RTI keeps linearising at the shifted plan
                self._lam = (self._lam[0], self.shift_multipliers_g(self._lam[1]))
            else:
                self._lam = None
            return v
        self._plan = None  # safe stop: no plan left
        self._lam = None
        return np.zeros(2)

    def _rti_prepare(self, v: np.ndarray) -> float:
        """RTI preparation for the next update around the shifted plan (before its state is known).

        While the reduced Hessian of the prepared QP is not positive definite (``rti.raised`` above
        :data:`~wheelbot_cas.mpc.rti.NONCONVEX`: the plan is near a saddle of the OCP, where one
        step a sample leaves it only slowly) and fewer than ``[mpc] rti_iterations`` QPs were
        prepared, the QP is solved at the *predicted* state (the plan's first node) and the next
        one prepared at its solution: more SQP iterations before the state is known, while the
        feedback stays one QP. A failed QP there keeps the point before it. With ``[mpc] linearisation =
        "residual"`` the point is first chosen between the shifted and the unshifted plan
        (:meth:`_choose_linearisation`).
        """
        from wheelbot_cas.mpc.rti import NONCONVEX

        rti = self.nlp.rti
        unshifted, self._unshifted = self._unshifted, None
        self.last_unshifted = False
        if self._plan is None or self._lam is None:
            self._prepared = False
            return 0.0
        self._prepared = True
        t0 = time.perf_counter()
        self._trial_qps = 0  # linearisation = "spliced": the QPs of its choice (:meth:`_splice_step_shorter`)
        if unshifted is not None:
            self._choose_linearisation(unshifted, v)
        w = self._plan
        lam_g = rti.sign * self._lam[1]
        elapsed = (time.perf_counter() - t0) + rti.prepare(w, lam_g, self.params(w[self._i_q0], v), self.lbw, self.ubw)
        its = 1
        while its < self.settings.rti_iterations and rti.raised[0] > NONCONVEX:
            q0 = w[self._i_q0].copy()
            step = rti.feedback(q0)
            elapsed += step.time_feedback + step.time_expand
            if not step.success:
                elapsed += rti.prepare(w, lam_g, self.params(q0, v), self.lbw, self.ubw)
                break
            w, lam_g, its = step.w, step.lam_g, its + 1
            self._plan, self._lam = w, (self._lam[0], rti.sign * lam_g)
            elapsed += rti.prepare(w, lam_g, self.params(q0, v), self.lbw, self.ubw)
        self.last_sqp_iterations = its + self._trial_qps
        return elapsed

    def _choose_linearisation(self, unshifted: tuple[np.ndarray, np.ndarray], v: np.ndarray) -> None:
        """``[mpc] linearisation = "residual"``: linearise the next update at the shifted plan (its last gap's
        multipliers made stationary) or at ``unshifted`` (this update's plan and multipliers), whichever has
        the smaller KKT residual (:func:`~wheelbot_cas.mpc.rti.candidate_function`) for the next OCP: its
        initial state the shifted plan's first node (the prediction), its previous input ``v``.

        A plan that is followed moves the state on, and the unshifted plan then violates the next initial
        state by a step; a plan that postpones its motion (after arrival with the BLF (21) terminal, whose
        minimum is not the target: the robot rests and the plan moves only at the horizon's end) is the next
        solution itself, and its shift is off by a step of that motion. The shifted plan's appended stage
        alone would give it a residual of order the terminal cost's gradient, hence the stationary tail.
        With ``linearisation = "spliced"`` the second candidate is ``unshifted`` spliced at its slowest node
        (:meth:`_spliced`), and where its residual is the smaller one the choice is confirmed by one QP step from
        each candidate (:meth:`_splice_step_shorter`).
        """
        rti = self.nlp.rti
        spliced = rti.linearisation == "spliced"
        if spliced:
            unshifted = self._spliced(*unshifted)
        p = self.params(self._plan[self._i_q0], v)
        w_u, lam_u = unshifted
        lam_s, r_s, r_u = rti.candidates((self._plan, self._lam[1], True), (w_u, lam_u, False), p, self.lbw, self.ubw)
        if r_u < r_s and (not spliced or self._splice_step_shorter(p, lam_s, w_u, lam_u)):
            self._plan, self._lam = w_u, (self._lam[0], lam_u)
            self.last_unshifted = True
        else:
            self._lam = (self._lam[0], lam_s)

    def _splice_step_shorter(self, p: np.ndarray, lam_s: np.ndarray, w_u: np.ndarray, lam_u: np.ndarray) -> bool:
        """``[mpc] linearisation = "spliced"``, where the splice ``w_u`` (multipliers ``lam_u``) has the smaller KKT
        residual: whether the QP step from it is shorter than the one from the shifted plan (multipliers ``lam_s``).

        Each candidate's QP is prepared and solved at the predicted state (the shifted plan's first node, the
        parameters ``p``), as the next update would; the step's length is ‖Δw‖∞ (a failed QP's: ∞, so two failed
        QPs keep the shifted plan). The candidate nearer to the next SQP iterate needs the shorter step. The KKT
        residuals alone compare two points far from a KKT point while the robot drives (r ≈ 5 … 760), and there
        picked a splice a step behind the robot once or a few times per run (TV ω up to 1.43× on 6 of the 16
        compare pairs, session 12); the step from that splice is longer (e.g. narrow-gap / BLF: 3.52 against
        1.94), while at a rest after arrival (target-near / BLF) the splice's is the shorter one. Two more QPs
        (preparation and solve each) on such updates only, counted in :attr:`last_sqp_iterations`; the
        preparation that follows sets up the chosen one again.
        """
        rti = self.nlp.rti
        q0 = self._plan[self._i_q0].copy()
        lengths = []
        for w, lam in ((self._plan, lam_s), (w_u, lam_u)):
            rti.prepare(w, rti.sign * lam, p, self.lbw, self.ubw)
            step = rti.feedback(q0)
            lengths.append(float(np.max(np.abs(step.w - w))) if step.success else math.inf)
        self._trial_qps += 2
        return lengths[1] < lengths[0]

    def _spliced(self, w: np.ndarray, lam_g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``[mpc] linearisation = "spliced"``: the plan ``w`` (and its multipliers) spliced at its node of least
        motion (:func:`~wheelbot_cas.mpc.ocp.splice_indices`): j = argmin_j ‖x̃_{j+1} − x̃_j‖∞ over j = 0 … N − 1
        (the first such node; the differences are correctly rounded, |·| and max exact and order-free, argmin takes the
        first minimum, so the node is the same on every CPU).

        The OCP does not depend on time, so the next solution keeps what the plan anchors to the horizon's end (a
        motion it postpones there: after arrival with the BLF (21) terminal) in place, and moves on by a step
        what it anchors to the present state (the motion from it). Where the plan rests at a node both halves
        meet there exactly; the candidate is off only by the plan's motion over that interval. At j = 0 it is
        the unshifted plan (``"residual"``'s candidate), off by the motion over the first interval — a step of
        the robot while it drives, which ``"residual"``'s comparison of residuals far from a KKT point can still
        pick (measured: at a rest against an obstacle's circle, picks at full speed spun the robot).
        """
        j = int(np.argmin(self.nlp.rti.motion(w)))  # compiled with the preparation (numpy's took ≈ 10 µs)
        maps = self._splices.get(j)
        if maps is None:
            maps = self._splices[j] = splice_indices(self.nlp.layout, j)
        return w[maps[0]], lam_g[maps[1]]

    def _rti_update(self, q: np.ndarray, v_prev: np.ndarray):
        """One real-time iteration: feedback with ``q`` (timed apart), then the next preparation."""
        rti, lay = self.nlp.rti, self.nlp.layout
        self.last_cold = False
        step = rti.feedback(q)
        success, status = step.success, step.status
        if success and _over_time(step.time_feedback, self.settings):
            success, status = False, STATUS_SOLVE_LIMIT
        self.last_stats = {"iter_count": step.iterations, "t_wall_total": step.time_feedback}
        t0 = time.perf_counter()
        if success:
            self._plan_age = 0
            v = step.w[self._i_v0].copy()
            self._plan = self.shift(step.w)
            self._lam = (np.zeros(lay.n_w), self.shift_multipliers_g(rti.sign * step.lam_g))
            if rti.linearisation in ("residual", "spliced"):
                self._unshifted = (step.w.copy(), rti.sign * step.lam_g)
        else:
            v = self._fallback()
        self.last_feedback_time = step.time_feedback
        elapsed = step.time_feedback + step.time_expand + (time.perf_counter() - t0) + self._rti_prepare(v)
        return v, success, status, step.iterations, elapsed


# ---------------------------------------------------------------------------
