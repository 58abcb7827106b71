"""checkers._zero_modulo_relations 173.

With more than RELATIONS_MAX (10) relations the clean function gives up (False) before any Groebner basis; the
mutant computes one. Both return False here; a spy on sympy.groebner tells them apart (0 calls against 1).
"""

import sympy

from wheelbot_cas.verify import checkers

calls = []
real = sympy.groebner


def spy(*a, **k):
    calls.append(len(a[0]))
    return real(*a, **k)


sympy.groebner = spy
xs = sympy.symbols("x1:12", real=True)
expr = sum(sympy.sin(x) for x in xs)  # 11 sin atoms: 11 relations s² + c² = 1; the numerator s1 + … + s11 is not 0
print("result:", checkers._zero_modulo_relations(expr), "groebner calls (number of relations):", calls)
