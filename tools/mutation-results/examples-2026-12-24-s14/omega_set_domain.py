"""claims.common.omega_set_domain 9 (judged equivalent).

The domain's name, box (every end) and description, and whether its e_psi ends are the module's exact constants:
the clean code and the mutant print the same.
"""

from wheelbot_cas.verify.claims import common as C
from wheelbot_cas.verify.claims.positioning import EQ16_D, EQ16_T

d = C.omega_set_domain(EQ16_D, EQ16_T)
e = [b for b in d.box if b[0] == "e_psi"][0]
print(repr(d.name), [(b[0], str(b[1]), str(b[2])) for b in d.box], repr(d.description))
print("e ends are the module's exact constants:", e[1] is C.MINUS_PI_EXACT, e[2] is C.PI_EXACT)
