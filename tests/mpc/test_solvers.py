"""The solver records (wheelbot_cas.config.mpc_solvers): one record per NLP solver, the rest derived."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.config.mpc_settings import SOLVERS, TERMINALS, MPCSettings, MPCSettingsError
from wheelbot_cas.config.mpc_solvers import CLOCK_OPTIONS, NLP_FUNCTIONS, SOLVER_RECORDS, wall_clock_limit
from wheelbot_cas.mpc import ocp
from wheelbot_cas.reporting import compare


def test_settings_admit_exactly_the_registered_solvers():
    assert SOLVERS == tuple(SOLVER_RECORDS) == ("ipopt", "fatrop", "rti")
    for name in SOLVERS:
        assert MPCSettings(solver=name).solver == name
    with pytest.raises(MPCSettingsError, match="must be one of ipopt, fatrop, rti") as err:
        MPCSettings(solver="sqpmethod")
    assert err.value.scenario_key == "mpc.solver"


@pytest.mark.parametrize("record", SOLVER_RECORDS.values(), ids=lambda r: r.name)
def test_record_plugin_is_in_casadi(record):
    has = ca.has_conic if record.kind == "rti" else ca.has_nlpsol
    assert record.name in SOLVERS and has(record.plugin)
    assert record.description and "\n" not in record.description


@pytest.mark.parametrize("record", SOLVER_RECORDS.values(), ids=lambda r: r.name)
def test_warm_options_change_only_the_record_warm_options(record):
    s = MPCSettings(N=5, max_iter=17, tol=1e-7)
    problem = ocp.build_ocp(s, 1, 2)
    cold = record.options(s, problem.structure, warm=False)
    warm = record.options(s, problem.structure, warm=True)
    assert {k: v for k, v in cold.items() if k != record.group} == {k: v for k, v in warm.items() if k != record.group}
    assert warm[record.group] == {**cold[record.group], **record.warm_options}
    limit = "iter_max" if record.kind == "rti" else "max_iter"
    assert cold[record.group][limit] == 17


def test_stage_structure_covers_the_nlp():
    """fatrop's manual structure adds up to the decision and constraint vectors of the layout."""
    for slack in (False, True):
        problem = ocp.build_ocp(MPCSettings(N=6, slack=slack), 1, 2)
        st, lay = problem.structure, problem.layout
        assert st.N == 6 and len(st.nx) == 7 and len(st.nu) == 7 and len(st.ng) == 7
        assert sum(st.nx) + sum(st.nu) == lay.n_w
        assert sum(st.ng) + 5 * st.N == lay.n_g == len(st.equality)  # the stages' own rows and the gaps
        assert st.equality == tuple(bool(lo == hi) for lo, hi in zip(problem.lbg, problem.ubg, strict=True))
        opts = SOLVER_RECORDS["fatrop"].options(MPCSettings(), st, warm=False)
        assert opts["structure_detection"] == "manual" and opts["nx"] == list(st.nx)


def test_read_stats():
    stats = {"success": True, "return_status": "Solve_Succeeded", "iter_count": 4, "t_wall_total": 2e-3}
    stats |= {f"t_wall_{f}": 1e-4 for f in NLP_FUNCTIONS}
    read = SOLVER_RECORDS["ipopt"].read(stats)
    assert (read.success, read.status, read.iterations, read.time_solver) == (True, "Solve_Succeeded", 4, 2e-3)
    assert read.time_functions == pytest.approx(5e-4) and read.time_linsol is None
    read = SOLVER_RECORDS["fatrop"].read({"return_status": 3, "fatrop": {"compute_sd_time": 1e-4}})
    assert (read.success, read.status, read.iterations) == (False, "fatrop return code 3", -1)
    assert read.time_functions is None and read.time_linsol == 1e-4


def test_comparison_derives_its_mpc_controllers_and_benchmark_from_the_registry():
    mpc = [k for k in compare.CONTROLLERS if k.law == "mpc"]
    assert [(k.mpc["solver"], k.mpc["terminal"]) for k in mpc] == [(s, t) for s in SOLVERS for t in TERMINALS]
    assert all(k.name == f"mpc-{k.mpc['solver']}-{k.mpc['terminal']}" for k in mpc)
    assert {o["solver"] for _, o in compare.BENCH_VARIANTS} == set(SOLVERS)
    assert all(name.startswith(o["solver"] + " ") for name, o in compare.BENCH_VARIANTS)
    assert compare.BENCH_TARGETS == {r.name: r.bench_target for r in SOLVER_RECORDS.values()}
    assert len({name for name, _ in compare.BENCH_VARIANTS}) == len(compare.BENCH_VARIANTS)


def test_structure_of_an_obstacle_free_ocp():
    problem = ocp.build_ocp(MPCSettings(N=3), 1, 0)
    assert problem.structure.ng == (5, 0, 0, 0) and np.all(problem.lbg == problem.ubg)


def _clock_options(options: dict) -> set[str]:
    """The keys of ``options`` (nested dicts included) that end a solve on the clock."""
    found = set()
    for key, value in options.items():
        if key in CLOCK_OPTIONS:
            found.add(key)
        if isinstance(value, dict):
            found |= _clock_options(value)
    return found


def test_no_solver_of_a_regenerated_report_stops_on_the_clock():
    """Every MPC controller of the comparison (also those of compare-random and of the tuned section,
    taken from ``compare.CONTROLLERS``) and every benchmark variant: its solvers' options, cold and warm
    (the RTI's cold start is IPOPT's), hold no wall- or CPU-time limit, so an iteration limit ends every
    solve and the committed rows do not depend on the machine. A real-time ``max_solve_time`` does add one."""
    from wheelbot_cas.config.scenario import parse_scenario

    structure = ocp.build_ocp(MPCSettings(N=5), 1, 1).structure
    case = compare.CASES[0]
    tables = [k.mpc for k in compare.CONTROLLERS if k.law == "mpc"]
    tables += [{"solver": name.split()[0], **o} for name, o in compare.BENCH_VARIANTS]
    assert len(tables) == len(SOLVERS) * len(TERMINALS) + len(compare.BENCH_VARIANTS)
    for table in tables:
        ctrl = compare.Controller("mpc-x", "mpc", "x", dict(table))
        s = parse_scenario(compare.scenario_data(case, ctrl)).mpc
        assert s.max_solve_time == 0.0, table
        records = (SOLVER_RECORDS[s.solver], SOLVER_RECORDS["ipopt"])  # ipopt: the RTI's cold start
        for record in records:
            for warm in (False, True):
                assert not _clock_options(record.options(s, structure, warm=warm)), (table, record.name)
    limited = MPCSettings(max_solve_time=0.25)
    assert _clock_options(SOLVER_RECORDS["ipopt"].options(limited, structure, warm=True)) == {"max_wall_time"}
    assert wall_clock_limit(limited, "max_wall_time") == {"max_wall_time": 0.25}
    with pytest.raises(ValueError, match="clock options"):
        wall_clock_limit(limited, "max_iter")
