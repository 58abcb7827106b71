"""search._search 302.

A search keeps the failures its confirmation did not confirm beside the confirmed counterexamples
("unconfirmed_failures"); the mutant reads e["confirmation"].get(None), so every example, the confirmed ones too, is
listed as unconfirmed (the verdicts do not change: part_against counts an unconfirmed failure only of its own kinds,
and a confirmed one of those kinds is a counterexample first). Prints the kinds and confirmation of the listed
unconfirmed failures of Theorem 2's search at the minimum budget: clean none, mutant the confirmed collision
(('collision', True)).
"""

from wheelbot_cas.verify import search

r = search.search_theorem2(search.MIN_BUDGET, 1)
print(r.verdict, [(e["kind"], e["confirmation"].get("confirmed")) for e in r.evidence.get("unconfirmed_failures", [])])
