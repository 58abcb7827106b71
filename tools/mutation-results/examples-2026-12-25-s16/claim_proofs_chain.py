"""certificates.claim_proofs 5.

claim_proofs runs a claim in a fresh audit context and appends, for a claim proved from lemmas, its chain record to
the prover calls; the mutant hands add_claim_chain None instead of the log, so a chain claim's claim_proofs raises
(TypeError: the chain record enumerates the log) and a directly proved claim is unchanged. Through the public API,
a claim object of two lemmas (one by the interval prover, one algebraic): the clean code prints the chain record,
the mutant's raises.
"""

from types import SimpleNamespace

import casadi as ca

from wheelbot_cas.verify import certificates, checkers, decompose


def run(ctx):
    x = ca.SX.sym("x")
    dom = checkers.Domain("d", (("x", -1.0, 1.0),), lambda v: {"x": v["x"]}, "x in [-1, 1]")
    a = checkers.check_inequality(ca.Function("g", [x], [x * x - 2], ["x"], ["out"]), dom)
    b = checkers.Result("proved", {"symbolic": "sympy: 0"})
    lemmas = [decompose.Lemma("a", "x² ≤ 2", a), decompose.Lemma("b", "x − x = 0", b)]
    return decompose.chain("x² − 2 ≤ 0 on [−1, 1]", lemmas, rule="both lemmas")


try:
    log = certificates.claim_proofs(SimpleNamespace(id="fake", run=run))
    print(len(log), "records; the last:", log[-1]["chain"], log[-1]["claim_chain"])
except Exception as exc:  # the mutant's
    print("raised", type(exc).__name__, exc)
