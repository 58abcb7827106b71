"""The generated controllers compiled into a shared library and called from Python.

The library holds the controller C of :func:`controller_files` plus a small harness
that loops the step functions over arrays, so thousands of states (each with its own
parameter struct) are evaluated in ONE ctypes call — this is how the equivalence
tests and the benchmark drive the C. The harness also reports ``sizeof`` and
``offsetof`` of the structs, checked against the numpy dtypes of :mod:`.params`.
"""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass
from functools import cache

import numpy as np

from wheelbot_cas.build import compiler as cbuild
from wheelbot_cas.codegen.controllers import DEFAULT_SPEC, ControllerSpec, controller_files
from wheelbot_cas.codegen.params import avoidance_dtype, positioning_dtype, real_dtype
from wheelbot_cas.codegen.templates import template


@dataclass(frozen=True)
class ControllerLibrary:
    """Loaded controllers of one precision; call :meth:`positioning` / :meth:`avoidance`."""

    lib: ctypes.CDLL
    precision: str
    spec: ControllerSpec
    build: cbuild.Build

    @property
    def real(self) -> np.dtype:
        return real_dtype(self.precision)

    def _ptr(self, a):
        return a.ctypes.data_as(ctypes.c_void_p)

    def positioning(self, states: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Law (9) at ``states`` (n×4: x, y, ψ, z) with ``params`` (n records) -> (out n×3, rc n)."""
        states = np.ascontiguousarray(states, dtype=self.real).reshape(-1, 4)
        params = np.ascontiguousarray(params, dtype=positioning_dtype(self.precision)).reshape(-1)
        n = states.shape[0]
        if params.shape[0] != n:
            raise ValueError(f"{n} states but {params.shape[0]} parameter records")
        out = np.empty((n, 3), self.real)
        rc = np.empty(n, np.int32)
        self.lib.wbh_positioning_many(n, self._ptr(states), self._ptr(params), self._ptr(out), self._ptr(rc))
        return out, rc

    def avoidance(self, states: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Law (22) at ``states`` (n×3: x, y, ψ) with ``params`` (n records) -> (out n×2, rc n)."""
        states = np.ascontiguousarray(states, dtype=self.real).reshape(-1, 3)
        dt = avoidance_dtype(self.precision, self.spec.max_obstacles)
        params = np.ascontiguousarray(params, dtype=dt).reshape(-1)
        n = states.shape[0]
        if params.shape[0] != n:
            raise ValueError(f"{n} states but {params.shape[0]} parameter records")
        out = np.empty((n, 2), self.real)
        rc = np.empty(n, np.int32)
        self.lib.wbh_avoidance_many(n, self._ptr(states), self._ptr(params), self._ptr(out), self._ptr(rc))
        return out, rc

    def latency_ns(self, law: str, states: np.ndarray, param: np.ndarray, reps: int) -> float:
        """Mean wall time of one step call [ns], over ``reps`` calls cycling through ``states``."""
        width = 4 if law == "positioning" else 3
        states = np.ascontiguousarray(states, dtype=self.real).reshape(-1, width)
        fn = getattr(self.lib, f"wbh_{law}_repeat")
        rec = np.ascontiguousarray(param)
        t0 = time.perf_counter()
        fn(ctypes.c_long(reps), states.shape[0], self._ptr(states), self._ptr(rec))
        return (time.perf_counter() - t0) / reps * 1e9


def _check_layout(lib: ctypes.CDLL, precision: str, spec: ControllerSpec) -> None:
    lib.wbh_layout.restype = ctypes.c_long
    pd, ad = positioning_dtype(precision), avoidance_dtype(precision, spec.max_obstacles)
    want = [pd.itemsize, ad.itemsize, ad.fields["n_obstacles"][1], ad.fields["obstacles"][1]]
    want.append(ad["obstacles"].base.itemsize)
    got = [lib.wbh_layout(i) for i in range(5)]
    if want != got:
        raise RuntimeError(f"C struct layout {got} differs from the numpy dtypes {want} ({precision})")


#: Compiler flags of the controller library beyond the project's own (``-O3 -fPIC``): the libm calls
#: need not set ``errno`` (the controllers never read it), so the compiler may treat them as pure
#: functions and schedule them early, where their latency overlaps the rest of the call. It changes
#: no bit of any output (tested against a build without it); measured 6–9 % less CPU per call.
BUILD_FLAGS = ("-fno-math-errno",)


@cache
def controller_library(
    precision: str = "double", spec: ControllerSpec = DEFAULT_SPEC, build_flags: tuple[str, ...] = BUILD_FLAGS
) -> ControllerLibrary:
    """Compile (or reuse from the cache) and load the controllers in ``precision``.

    ``build_flags`` replace :data:`BUILD_FLAGS` (the tests build without them to compare).

    Raises
    ------
    CompilerNotFoundError
        No C compiler (the CasADi VM path of the toolkit still works).
    """
    real_dtype(precision)
    sources = {**controller_files(spec), "wbh_harness.c": template("wbh_harness.c")}
    flags = (*build_flags, *(("-DWHEELBOT_FLOAT",) if precision == "float" else ()))
    variant = f"{precision}, switch order n = {spec.n}, {spec.max_obstacles} obstacle slots"
    if build_flags != BUILD_FLAGS:
        variant += f", flags {' '.join(build_flags) or 'none extra'}"
    build = cbuild.build_shared(f"wheelbot_controllers_{precision}", sources, flags, variant=variant)
    lib = cbuild.load(build)
    restype = ctypes.c_double if precision == "double" else ctypes.c_float
    for name in ("wbh_positioning_repeat", "wbh_avoidance_repeat"):
        getattr(lib, name).restype = restype
    _check_layout(lib, precision, spec)
    return ControllerLibrary(lib, precision, spec, build)
