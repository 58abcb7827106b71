"""claims.common.positioning_domain 3 (a soundness survivor).

"K1 <= 4 on the positioning domain" is false (the domain's gains: K1 in [0.1, 10]). The clean code refutes it; with
the mutant the default gains are the Fig. 6 point (K1 = 4) and it is proved.
"""

from wheelbot_cas.verify.claims.common import S, ineq, positioning_domain

dom = positioning_domain()
print("K1 range:", [b for b in dom.box if b[0] == "K1"])
print("verdict:", ineq(S["K1"] - 4.0, dom, "k1_le_4").verdict)
