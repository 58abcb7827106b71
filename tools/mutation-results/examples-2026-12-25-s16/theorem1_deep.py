"""search.search_theorem1 8.

search_theorem1(deep=True) searches at least DEEP_BUDGET = 1 000 000 runs (its docstring); the mutant passes deep=None
to _search, so it runs only the budget it is given (the audit passes its own budget and is unchanged).
Stops the search at its budget check (no run simulated) and prints the budget settled on: clean
1000000, mutant 200.
"""

from wheelbot_cas.verify import search

check = search._check_budget


class Budget(Exception):
    pass


def spy(budget, deep):
    raise Budget(check(budget, deep))


search._check_budget = spy
try:
    search.search_theorem1(search.MIN_BUDGET, 0, deep=True)
except Budget as b:
    print("budget", b.args[0])
