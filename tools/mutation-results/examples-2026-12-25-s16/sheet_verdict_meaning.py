"""audit.sheet 61.

The derivation sheet's paragraph "What a verdict means" ends "**inconclusive** — the checks could not decide (the
reason is given)."; the mutant wraps the last line in "XX…XX". No selected test compared the sheet's fixed prose
with the committed symbolic/README.md (only the byte-compared audit, not in the selection, would). Prints the line.
"""

from wheelbot_cas.verify import audit

print([ln for ln in audit.sheet([], {}).split("\n") if "could not decide" in ln])
