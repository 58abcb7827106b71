"""The law registry: one :class:`LawSpec` record per control law, everything else derived from it.

A law is one entry of :data:`LAW_SPECS`: its Function builder (eqs. (9)–(10), (22)–(24),
[8], [16], [17]), its gains with their signs and defaults, the ``[field]`` keys it needs,
the per-obstacle keys, its gain constraints ((11), (25), [8]) as CasADi Functions, whether
the C backends support it, and whether it is a receding-horizon controller (the MPC, not a
Function). The scenario schema (:mod:`wheelbot_cas.config.scenario`), problem building
(:mod:`wheelbot_cas.sim.problem`), the batch C engine, the simulation dispatch and the
README's law tables (:func:`readme_law_tables`) all read these records: adding a law is
adding one record (and its builder in :mod:`wheelbot_cas.graph.laws`).

Nothing here builds a Function at import: builders and constraints are called on use
(and cached by :mod:`wheelbot_cas.graph.laws`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from wheelbot_cas.graph import laws
from wheelbot_cas.graph.laws import GainConstraint

#: The signs a gain may be required to have.
SIGNS = ("positive", "negative", "any")


@dataclass(frozen=True)
class GainSpec:
    """One gain of a law: a key of the scenario's ``[gains]`` table and an input of its Function.

    Attributes
    ----------
    name : str
        The key, and the name of the law Function's input.
    sign : {"positive", "negative", "any"}
        The sign condition checked on the value (e.g. ``k_beta < 0`` of [8]).
    default : float or None
        The value when the key is not given; ``None``: the key is required.
    doc : str
        What the gain is, in words (for readers of the registry).
    """

    name: str
    sign: str = "positive"
    default: float | None = None
    doc: str = ""

    def __post_init__(self):
        if self.sign not in SIGNS:
            raise ValueError(f"gain {self.name!r}: sign must be one of {', '.join(SIGNS)}, got {self.sign!r}")

    @property
    def required(self) -> bool:
        """Whether a scenario must give this gain (it has no default)."""
        return self.default is None


@dataclass(frozen=True)
class FieldKey:
    """One key of the scenario's ``[field]`` table that a law uses.

    Attributes
    ----------
    name : str
        The key (an attribute of :class:`wheelbot_cas.config.scenario.Field`).
    default : float or None
        ``None``: required; NaN: optional and "not given" when absent; a number: the default
        (the same as :class:`~wheelbot_cas.config.scenario.Field`'s).
    doc : str
        A note on the key for the README's table, e.g. ``"cut-off of (18)"``.
    function_input : bool
        Whether the key is an input of the law's Function of the same name; ``False`` for
        the switch order ``n`` of (19) (an argument of the builder) and for keys only the
        scenario checks and the plots use (χ_a, χ_b of ``apf``/``gaussian``: the start
        check, the drawn circles).
    """

    name: str
    default: float | None = None
    doc: str = ""
    function_input: bool = True

    @property
    def required(self) -> bool:
        """Whether a scenario must give this key (it has no default)."""
        return self.default is None


@dataclass(frozen=True)
class LawSpec:
    """The record of one control law: everything the toolkit needs to know about it.

    Attributes
    ----------
    name : str
        The value of a scenario's ``law`` key.
    equation : str
        Where the law is printed: the paper's equation numbers (``"(9)–(10)"``,
        ``"(22)–(24) on (20)/(21)"``) or the reference (``"[8]"``).
    description : str
        One line on the law.
    builder : callable (n, m) -> casadi.Function, or None
        The law Function for switch order ``n`` of (19) and ``m`` obstacles (laws that use
        neither ignore them); ``None`` for a receding-horizon controller.
    gains : tuple of GainSpec
        The ``[gains]`` keys, in the order a scenario normalises them; each is an input of
        the builder's Function.
    field : tuple of FieldKey
        The ``[field]`` keys the law uses (empty: the law has no field and refuses a
        ``[field]`` table); those with ``function_input`` are inputs of the builder's Function.
    obstacle_keys : tuple of str
        Keys an ``[[obstacles]]`` table may give besides ``x``, ``y`` (they override the
        field's value for that obstacle).
    takes_obstacles : bool
        Whether the law avoids obstacles (``[[obstacles]]`` tables are accepted).
    constraints : callable () -> tuple of GainConstraint, or None
        The gain constraints ((11), (25), [8]) as CasADi Functions of gain names and
        ``u_max``/``omega_max``; see :meth:`gain_constraints`.
    constraint_doc : str
        The constraints in words for the README, without their equation number.
    c_batch : bool
        The batch C engine (:mod:`wheelbot_cas.sim.batch`, ``backend="c"``) runs the law.
    c_embedded : bool
        Embedded C controllers are generated for the law (:mod:`wheelbot_cas.codegen`).
    skip_far_obstacles : bool
        The law's field adds exactly zero beyond χ_a, so the batch engine may evaluate each
        step with only the obstacles within χ_a + dt·u_max (law (22) on the BLF (21)).
    receding_horizon : bool
        The law is a receding-horizon controller (:mod:`wheelbot_cas.mpc.controller`), not a
        Function; it takes its settings from the scenario's ``[mpc]`` table.
    field_only_with_obstacles : bool
        The field keys are required only when obstacles (or a ``[field]`` table) are given.
    field_note : str
        What the field is for, appended to the "missing required table" error and the README.
    """

    name: str
    equation: str
    description: str
    builder: Callable[[int, int], ca.Function] | None
    gains: tuple[GainSpec, ...] = ()
    field: tuple[FieldKey, ...] = ()
    obstacle_keys: tuple[str, ...] = ()
    takes_obstacles: bool = False
    constraints: Callable[[], tuple[GainConstraint, ...]] | None = None
    constraint_doc: str = ""
    c_batch: bool = False
    c_embedded: bool = False
    skip_far_obstacles: bool = False
    receding_horizon: bool = False
    field_only_with_obstacles: bool = False
    field_note: str = ""

    def __post_init__(self):
        if (self.builder is None) != self.receding_horizon:
            raise ValueError(f"law {self.name!r}: a builder exactly when the law is not receding-horizon")
        if self.obstacle_keys and not self.takes_obstacles:
            raise ValueError(f"law {self.name!r}: obstacle keys for a law that takes no obstacles")

    @property
    def gain_defaults(self) -> dict[str, float | None]:
        """Gain name -> default (``None``: required), in the gains' order."""
        return {g.name: g.default for g in self.gains}

    @property
    def field_defaults(self) -> dict[str, float | None]:
        """Field key -> default (``None``: required), in the keys' order."""
        return {k.name: k.default for k in self.field}

    def function(self, n: int = 1, m: int = 0) -> ca.Function:
        """The law Function for switch order ``n`` of (19) and ``m`` obstacles.

        Raises
        ------
        ValueError
            For a receding-horizon law (not a Function).
        """
        if self.builder is None:
            raise ValueError(
                f"law {self.name!r} is a receding-horizon controller, not a Function; see wheelbot_cas.mpc.controller"
            )
        return self.builder(n, m)

    def gain_constraints(self) -> tuple[GainConstraint, ...]:
        """The gain constraints ((11), (25), [8]) as Functions; empty when the law has none."""
        return self.constraints() if self.constraints else ()


def _fixed(build: Callable[[], ca.Function]) -> Callable[[int, int], ca.Function]:
    """A builder ``(n, m) -> Function`` for a law that uses neither n nor m."""

    def builder(n: int, m: int) -> ca.Function:
        return build()

    builder.__name__ = builder.__qualname__ = build.__name__
    builder.__doc__ = build.__doc__
    return builder


def _on_m(build: Callable[[int], ca.Function]) -> Callable[[int, int], ca.Function]:
    """A builder ``(n, m) -> Function`` for a law on m obstacles that has no switch order."""

    def builder(n: int, m: int) -> ca.Function:
        return build(m)

    builder.__name__ = builder.__qualname__ = build.__name__
    builder.__doc__ = build.__doc__
    return builder


_K1_KS = (
    GainSpec("K1", doc="speed gain K₁ of u = −tanh[K₁ d_s p(e_ψs)] u_max (22)"),
    GainSpec("Ks", doc="heading gain K_s of ω = ψ̇_s + K_s tanh(e_ψs) (22)"),
)
#: the field (19)–(21) of the BLF: the avoidance law's, and the MPC's constraints and terminal cost
_BLF_FIELD = (
    FieldKey("beta"),
    FieldKey("delta"),
    FieldKey("n", function_input=False),
    FieldKey("chi_a"),
    FieldKey("chi_b", doc="χa > χb"),
)

#: The registry: law name -> its record, in the order the CLI and the README list them.
LAW_SPECS: dict[str, LawSpec] = {
    s.name: s
    for s in (
        LawSpec(
            "positioning",
            "(9)–(10)",
            "anti-saturation positioning law of the paper",
            _fixed(laws.positioning),
            gains=(
                GainSpec("K1", doc="speed gain K₁ of u = tanh[K₁ d p(e_ψ)] u_max"),
                GainSpec("Kp", doc="proportional heading gain K_p"),
                GainSpec("Ki", doc="integral heading gain K_i (ż = e_ψ, (12))"),
            ),
            constraints=laws.positioning_constraints,
            constraint_doc="0 < u_max K1 < Kp, Kp + √Ki π < ω_max",
            c_batch=True,
            c_embedded=True,
        ),
        LawSpec(
            "ipc",
            "[17] (reconstruction)",
            "switching law of Fabregas et al. (IPC), reconstructed",
            _fixed(laws.ipc),
            gains=(
                GainSpec("K1", doc="speed gain of min(K₁ d p, u_max)"),
                GainSpec("Kp", doc="proportional heading gain"),
                GainSpec("Ki", doc="gain on the per-sample sum Σe"),
                GainSpec("K_r", default=0.025, doc="stop radius: u = 0 once d < K_r"),
                GainSpec("sample_time", default=0.05, doc="sample time T of the sum Σe (ż = e/T)"),
            ),
            c_batch=True,
        ),
        LawSpec(
            "villela",
            "[16]",
            "law of Villela et al.: ω = ω_max sin e_ψ, u = u_max min(d/K_r, 1)",
            _fixed(laws.villela),
            gains=(GainSpec("K_r", default=0.025, doc="slow-down radius"),),
            c_batch=True,
        ),
        LawSpec(
            "siegwart",
            "[8]",
            "polar-coordinate law of Siegwart: v = k_ρ ρ, ω = k_α α + k_β β",
            _fixed(laws.siegwart),
            gains=(
                GainSpec("k_rho", doc="distance gain k_ρ"),
                GainSpec("k_alpha", doc="bearing gain k_α"),
                GainSpec("k_beta", sign="negative", doc="final-heading gain k_β"),
                GainSpec("psi_goal", sign="any", default=0.0, doc="final heading [rad]"),
            ),
            constraints=laws.siegwart_constraints,
            constraint_doc="k_alpha − k_rho > 0",
            c_batch=True,
        ),
        LawSpec(
            "avoidance",
            "(22)–(24) on (20)/(21)",
            "anti-saturation obstacle-avoidance law of the paper, on the BLF (21)",
            laws.avoidance,
            gains=_K1_KS,
            field=_BLF_FIELD,
            obstacle_keys=("beta", "delta"),
            takes_obstacles=True,
            constraints=laws.field_law_constraints,
            constraint_doc="K1 u_max ≤ ω_max",
            c_batch=True,
            c_embedded=True,
            skip_far_obstacles=True,
        ),
        LawSpec(
            "apf",
            "(22) on (6)+(7)",
            "traditional APF law of Fig. 13: the structure of (22) on the classic field",
            _on_m(laws.apf),
            gains=_K1_KS,
            field=(
                FieldKey("beta"),
                FieldKey("delta0", doc="influence distance of (7)"),
                FieldKey("mu", default=1.0),
                FieldKey("chi_a", default=math.nan, function_input=False),
                FieldKey("chi_b", default=math.nan, function_input=False),
            ),
            obstacle_keys=("beta",),
            takes_obstacles=True,
            constraints=laws.field_law_constraints,
            constraint_doc="K1 u_max ≤ ω_max",
            c_batch=True,
        ),
        LawSpec(
            "gaussian",
            "(22) on (18)",
            "law (22) on the hard-switched Gaussian field (18), the comparison of Fig. 10",
            _on_m(laws.gaussian),
            gains=_K1_KS,
            field=(
                FieldKey("beta"),
                FieldKey("delta", doc="Gaussian width"),
                FieldKey("delta0", doc="cut-off of (18)"),
                FieldKey("chi_a", default=math.nan, function_input=False),
                FieldKey("chi_b", default=math.nan, doc="drawn; start check", function_input=False),
            ),
            obstacle_keys=("beta", "delta"),
            takes_obstacles=True,
            constraints=laws.field_law_constraints,
            constraint_doc="K1 u_max ≤ ω_max",
            c_batch=True,
        ),
        LawSpec(
            "mpc",
            "NMPC on (1), after Canudas de Wit",
            "input-constrained nonlinear MPC (after Canudas de Wit), obstacles as constraints",
            None,
            field=_BLF_FIELD,  # the field (20)/(21) of the avoidance law
            obstacle_keys=("beta", "delta"),
            takes_obstacles=True,
            receding_horizon=True,
            field_only_with_obstacles=True,
            field_note="with obstacles (constraints chi >= chi_b + margin, BLF terminal cost)",
        ),
    )
}

#: Laws that are a ``casadi.Function`` (every law but the receding-horizon ones), in registry order.
LAWS = tuple(n for n, s in LAW_SPECS.items() if not s.receding_horizon)
#: Laws driven by a potential field (Function laws that take obstacles).
FIELD_LAWS = tuple(n for n in LAWS if LAW_SPECS[n].takes_obstacles)
#: Controllers that are not a ``casadi.Function`` law (:mod:`wheelbot_cas.mpc.controller`).
RECEDING_HORIZON = tuple(n for n, s in LAW_SPECS.items() if s.receding_horizon)
#: Every value of a scenario's ``law`` key.
ALL_LAWS = tuple(LAW_SPECS)


def law_function(law: str, n: int = 1, m: int = 0) -> ca.Function:
    """The Function of ``law`` (one of :data:`LAWS`) for switch order n of (19) and m obstacles.

    Eqs. (9)–(10) (``positioning``), (22)–(24) on (20)/(21) (``avoidance``), (22) on (6)+(7)
    (``apf``) and on (18) (``gaussian``), [8], [16], [17]; see :data:`LAW_SPECS`.

    Raises
    ------
    ValueError
        For an unknown law, or a receding-horizon one (not a Function).
    """
    spec = LAW_SPECS.get(law)
    if spec is None:
        raise ValueError(f"unknown law {law!r}; expected one of {', '.join(LAWS)}")
    return spec.function(n, m)


def gain_constraints(law: str) -> tuple[GainConstraint, ...]:
    """The gain constraints of ``law`` as Functions of the gains (empty for an unknown law).

    ``positioning``: eq. (11), 0 < u_max K₁ < K_p and K_p + √K_i π < ω_max.
    ``avoidance``, ``apf``, ``gaussian``: eq. (25), K₁ u_max ≤ ω_max (K_s > 0 is a sign condition).
    ``siegwart``: the local stability condition of [8], k_α − k_ρ > 0 (k_ρ > 0, k_β < 0 are sign conditions).
    """
    spec = LAW_SPECS.get(law)
    return spec.gain_constraints() if spec else ()


# ---------------------------------------------------------------------------
# the README's law tables, rendered from the records


def _number(x: float) -> str:
    return f"{x:g}"


def _gain_cell(g: GainSpec) -> str:
    notes = {"negative": ["< 0"], "any": ["any real"]}.get(g.sign, [])
    if g.default is not None:
        notes.append(f"default {_number(g.default)}")
    return f"`{g.name}`" + (f" ({', '.join(notes)})" if notes else "")


def _field_cell(k: FieldKey) -> str:
    notes = [f"default {_number(k.default)}"] if k.default is not None and not math.isnan(k.default) else []
    notes += [k.doc] if k.doc else []
    return f"`{k.name}`" + (f" ({'; '.join(notes)})" if notes else "")


def _constraint_cell(spec: LawSpec, shown: set[str]) -> str:
    """The constraint in words; a constraint already shown in full by an earlier row by its equation only."""
    cs = spec.gain_constraints()
    if not cs:
        return "—"
    equation = cs[0].equation
    if equation in shown:
        return equation
    shown.add(equation)
    return spec.constraint_doc if equation == spec.equation else f"{equation}: {spec.constraint_doc}"


def gains_table() -> str:
    """The README's "Gains per law" table (Markdown), from :data:`LAW_SPECS`."""
    rows = ["| law | equation | gains | gain constraint checked |", "|---|---|---|---|"]
    shown: set[str] = set()
    for spec in LAW_SPECS.values():
        gains = ", ".join(_gain_cell(g) for g in spec.gains) or (
            "— (settings: the `[mpc]` table)" if spec.receding_horizon else "—"
        )
        rows.append(f"| `{spec.name}` | {spec.equation} | {gains} | {_constraint_cell(spec, shown)} |")
    return "\n".join(rows) + "\n"


def field_table() -> str:
    """The README's "Field keys per law" table (Markdown), from :data:`LAW_SPECS`."""
    rows = ["| law | required | optional |", "|---|---|---|"]
    for spec in LAW_SPECS.values():
        if not spec.field:
            continue
        required = ", ".join(_field_cell(k) for k in spec.field if k.required)
        if spec.field_only_with_obstacles:
            required += f"; only {spec.field_note}" if spec.field_note else "; only with obstacles"
        optional = ", ".join(_field_cell(k) for k in spec.field if not k.required) or "—"
        rows.append(f"| `{spec.name}` | {required} | {optional} |")
    return "\n".join(rows) + "\n"


def obstacle_keys_sentence() -> str:
    """The README's sentence on the per-obstacle keys, from :data:`LAW_SPECS`."""
    keys = dict.fromkeys(k for s in LAW_SPECS.values() for k in s.obstacle_keys)
    parts = [f"`{k}` ({', '.join(n for n, s in LAW_SPECS.items() if k in s.obstacle_keys)})" for k in keys]
    return f"Per obstacle, {' and '.join(parts)} override the field's value.\n"


def readme_law_tables() -> str:
    """The README's law tables ("Gains per law", "Field keys per law" and the per-obstacle keys).

    README.md contains exactly this text (a test checks it), so the README cannot drift from
    :data:`LAW_SPECS`.
    """
    return (
        "Gains per law (all must be > 0 unless noted; *default* means optional):\n\n"
        + gains_table()
        + "\nField keys per law (all > 0; `n` an integer ≥ 1):\n\n"
        + field_table()
        + "\n"
        + obstacle_keys_sentence()
    )


def law_choices() -> str:
    """The laws as the README's scenario example lists them: ``positioning | ipc | … | mpc``."""
    return " | ".join(LAW_SPECS)
