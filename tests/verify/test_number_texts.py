"""The exact texts of numbers in verify's records (issue 17 item 5, helper ``mver``).

``certificates.dyadic_text`` / ``parse_dyadic`` write and read the exact box ends and bounds of the certificates
(a replay reads them back); ``checkers.num`` rounds the figures of the evidence to 6 significant digits. Expected
texts are worked out by hand: 3/8 = 3·2⁻³ → ``0x3p-3``, 12 = 3·2² → ``0x3p2``.
"""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from mpmath import libmp

from wheelbot_cas.verify import certificates, checkers


@pytest.mark.parametrize(
    "q, text",
    [
        (Fraction(0), "0x0p0"),
        (Fraction(1), "0x1p0"),
        (Fraction(-1), "-0x1p0"),
        (Fraction(3, 8), "0x3p-3"),
        (Fraction(-3, 8), "-0x3p-3"),
        (Fraction(12), "0x3p2"),  # the mantissa is odd: trailing factors of 2 go to the exponent
        (Fraction(255, 16), "0xffp-4"),  # hexadecimal mantissa
        (Fraction(1, 2**1074), "0x1p-1074"),
        (7, "0x7p0"),  # an int
    ],
)
def test_dyadic_text_by_hand_and_back(q, text):
    assert certificates.dyadic_text(q) == text
    assert certificates.parse_dyadic(text) == Fraction(q)


def test_dyadic_text_of_an_mpmath_raw_float_is_its_exact_value():
    raw = libmp.from_man_exp(-5, -7)  # −5/128
    assert certificates.dyadic_text(raw) == "-0x5p-7"


@pytest.mark.parametrize("q", [Fraction(1, 3), Fraction(5, 6), Fraction(-1, 10)])
def test_a_non_dyadic_fraction_has_no_dyadic_text(q):
    with pytest.raises(ValueError, match=rf"dyadic_text: {q} is not dyadic"):
        certificates.dyadic_text(q)


@pytest.mark.parametrize("bad", ["3p2", "0x3", "-3p2", "1.5", ""])
def test_a_text_that_is_not_dyadic_is_refused_by_name(bad):
    with pytest.raises(ValueError, match=r"not an exact dyadic text"):
        certificates.parse_dyadic(bad)


def test_the_dyadic_text_of_every_double_is_exact():
    for v in (0.1, -2.5e-300, 1.7976931348623157e308, math.pi, 5e-324):
        assert certificates.parse_dyadic(certificates.dyadic_text(Fraction(v))) == Fraction(v)


@pytest.mark.parametrize(
    "x, digits, out",
    [
        (1.23456789, 6, 1.23457),  # 6 significant digits, round half to even on the decimal text
        (-1.23456789, 6, -1.23457),
        (123456789.0, 6, 123457000.0),
        (0.000123456789, 6, 0.000123457),
        (2.0, 6, 2.0),
        (1.23456789, 3, 1.23),
        (0.0, 6, 0.0),
    ],
)
def test_num_rounds_to_significant_digits(x, digits, out):
    assert checkers.num(x, digits) == out
    assert type(checkers.num(x, digits)) is float


def test_num_rounds_to_6_significant_digits_by_default():
    assert checkers.num(1.23456789) == 1.23457
    assert checkers.num(-98765.4321) == -98765.4


def test_num_of_none_and_of_non_finite_values():
    assert checkers.num(None) is None
    assert checkers.num(float("inf")) == "inf" and checkers.num(float("-inf")) == "-inf"
    assert checkers.num(float("nan")) == "nan"


def test_the_measured_mutation_run_as_claims_json_quotes_it(tmp_path):
    import json

    from wheelbot_cas.verify import mutation

    assert mutation.measured_summary(None) is None
    measured = {
        "mode": "m",
        "mutants": 3,
        "population": 9,
        "per_origin": {"printed": 1},
        "total": {"killed": 2},
        "rows": [1, 2, 3],  # the rows are not quoted
    }
    s = mutation.measured_summary(measured)
    assert s == {
        "source": s["source"],
        "mode": "m",
        "mutants": 3,
        "population": 9,
        "per_origin": {"printed": 1},
        "total": {"killed": 2},
    }
    assert mutation.measured_summary({"mode": "m"}) == {"source": s["source"], "mode": "m"}  # absent keys left out
    # the source named is the file load_measured reads, in the committed symbolic/ folder
    folder = tmp_path / "symbolic"
    rel = s["source"].split("/", 1)[1]
    (folder / rel).parent.mkdir(parents=True)
    (folder / rel).write_text(json.dumps(measured))
    assert s["source"].startswith("symbolic/") and mutation.load_measured(folder) == measured


def test_a_certificates_domain_text_is_each_variable_with_its_exact_ends():
    import sympy

    from wheelbot_cas.tape import interpreter

    pi = interpreter.ExactConstant("pi", sympy.pi)
    d = checkers.Domain("D", (("x", -0.375, 12.0), ("p", pi, pi)), lambda v: dict(v))
    # −0.375 = −3·2⁻³, 12 = 3·2²; an exact constant by its name and its value's text
    assert certificates._domain_text(d) == [
        ["x", "-0x3p-3", "0x3p2"],
        ["p", {"exact": "pi", "value": "pi"}, {"exact": "pi", "value": "pi"}],
    ]


def test_a_domain_describes_its_box_rounded_and_gives_its_ends_as_doubles():
    import sympy

    from wheelbot_cas.tape import interpreter

    pi = interpreter.ExactConstant("pi", sympy.pi)
    d = checkers.Domain("D", (("x", -1.23456789, 2.0), ("p", pi, pi)), lambda v: dict(v), "words")
    assert d.describe() == {"name": "D", "box": {"x": [-1.23457, 2.0], "p": [3.14159, 3.14159]}, "description": "words"}
    assert d.names == ["x", "p"]
    assert d.lo.tolist() == [-1.23456789, math.pi] and d.hi.tolist() == [2.0, math.pi]
    assert d.lo.dtype == float and d.hi.dtype == float
