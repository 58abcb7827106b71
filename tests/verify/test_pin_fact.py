"""checkers.pin_fact, case by case: how branch pinning dismisses a sub-box for one branch combination — "miss",
"contradiction", "outside", "pinned: …" — or leaves it (None, with the solution where a counterexample may lie).

Session 18 (issue 17): the in-process coverage of the mutmut selection showed no selected test reaching the
"outside" dismissal nor the comparison that cannot be decided (a complex pinned value); the ground truth of each
case is worked out in its comment.
"""

import pytest
import sympy

from wheelbot_cas.tape import branches
from wheelbot_cas.verify import checkers

x, y = sympy.symbols("x y", real=True)
NAMES = {x: 0, y: 1}
ZERO, POS, NEG = branches.interval_zero(), branches._POS, branches._NEG
HALF = sympy.Rational(1, 2)


def _pin(conditions, diffs, box):
    cache: dict = {}

    def enclose(e, b):
        return checkers._enclosure_of(e, NAMES, b, cache)

    return checkers.pin_fact(conditions, diffs, NAMES, box, enclose, {})


def test_a_condition_whose_enclosure_misses_its_interval_is_a_miss():
    # x − 5 ∈ [−5, −4] on x ∈ [0, 1]: never 0
    assert _pin([(x - 5, ZERO)], [x], [(0.0, 1.0), (0.0, 3.0)]) == ("miss", None)


def test_conditions_that_pin_a_point_outside_the_box_dismiss_it():
    # x − y = 0 and x + y − 3 = 0 pin x = y = 3/2; each enclosure ([−3, 1] twice) holds 0 on [0, 1] × [0, 3], but
    # x = 3/2 is outside [0, 1]
    assert _pin([(x - y, ZERO), (x + y - 3, ZERO)], [x - y], [(0.0, 1.0), (0.0, 3.0)]) == ("outside", None)


def test_a_difference_that_vanishes_at_the_pinned_point_is_dismissed_with_that_point():
    # the same point inside [0, 2] × [0, 3]: x − y is 0 there
    fact, sol = _pin([(x - y, ZERO), (x + y - 3, ZERO)], [x - y], [(0.0, 2.0), (0.0, 3.0)])
    assert fact == "pinned: x = 3/2, y = 3/2" and sol == {x: sympy.Rational(3, 2), y: sympy.Rational(3, 2)}


def test_a_difference_that_does_not_vanish_there_leaves_the_box_with_the_point():
    fact, sol = _pin([(x - y, ZERO), (x + y - 3, ZERO)], [sympy.Integer(1)], [(0.0, 2.0), (0.0, 3.0)])
    assert fact is None and sol == {x: sympy.Rational(3, 2), y: sympy.Rational(3, 2)}


def test_pinned_variables_are_named_in_name_order():
    # 2x − 1 = 0 and y − x − 1 = 0: x = 1/2, then y = 3/2 (substituted)
    fact, sol = _pin([(y - x - 1, ZERO), (2 * x - 1, ZERO)], [x - HALF], [(0.0, 1.0), (0.0, 3.0)])
    assert fact == "pinned: x = 1/2, y = 3/2" and sol == {x: HALF, y: sympy.Rational(3, 2)}


@pytest.mark.parametrize(
    "conditions",
    [
        [(sympy.sqrt(2) * (x - y), POS), (x - y, NEG)],  # √2 > 0 divided out: x − y > 0 and < 0
        [((1 - sympy.sqrt(2)) * (x - y), POS), (x - y, POS)],  # 1 − √2 < 0: x − y < 0 and > 0
    ],
    ids=["positive factor", "negative factor"],
)
def test_conditions_that_contradict_once_their_constant_factors_are_divided_out(conditions):
    assert _pin(conditions, [x], [(0.0, 1.0), (0.0, 3.0)]) == ("contradiction", None)


def test_a_pinned_value_that_cannot_be_compared_with_the_box_is_not_outside():
    # x − i = 0 pins x = i: no order with the box's ends (TypeError), so the box is not dismissed as "outside"
    assert _pin([(x - sympy.I, ZERO)], [x - HALF], [(0.0, 1.0), (0.0, 3.0)]) == (None, {x: sympy.I})


def test_a_slice_that_pins_no_number_is_not_compared_with_the_box():
    # x·y − 1 = 0 and x − y = 0: only x = y is linear (a slice, no number): not dismissed
    assert _pin([(x * y - 1, ZERO), (x - y, ZERO)], [x - HALF], [(0.0, 1.0), (0.0, 3.0)]) == (None, {x: y})
