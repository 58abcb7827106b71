"""The derivation sheet's mutation section quotes the committed measured run (mutation.markdown with ``measured``).

Session 18 (issue 17): no selected test ran this branch in-process — the sheet that quotes the run is compared
only with the committed symbolic/README.md, a byte-compared file the mutation score does not count — so its 48
mutants (the section's words, the tables' titles and rows, the listing's keys) had no test that could see them.
The run quoted is a small synthetic one, every table with its own rows, so a table built from the wrong rows or
titled wrongly shows; the committed run's own section is checked too.
"""

import json
from pathlib import Path

import pytest

from wheelbot_cas.verify import mutation

SYMBOLIC = Path(__file__).resolve().parents[2] / "symbolic"


def _row(killed, survived, **more):
    r = {"killed": killed, "survived": survived, "equivalent": 0, "true": 0, "corrects": 0, "left": 0, **more}
    r["score"] = killed / (killed + survived)
    return r


def _measured(population=True):
    m = {
        "mode": "sample 12 seed 3",
        "mutants": 12,
        "total": _row(9, 2, equivalent=1),
        "per_origin": {"printed": _row(7, 2, equivalent=1), "lemma": _row(2, 0)},
        "per_kind": {"identity": _row(5, 1, equivalent=1), "inequality": _row(4, 1)},
        "per_operator": {"neg": _row(3, 0), "twice": _row(3, 1), "power": _row(2, 1, equivalent=1), "swap": _row(1, 0)},
        "per_claim": {"eq10": _row(9, 2, equivalent=1)},
        "lists": {
            "survived": [
                {"check": "eq10#0", "origin": "printed", "operator": "twice", "site": "mul@3", "verdict": "proved"},
                {"check": "eq10#1", "origin": "printed", "operator": "power", "site": "pow@1", "verdict": "holds"},
            ],
            "equivalent": [
                {"check": "eq10#0", "origin": "printed", "operator": "power", "site": "sq@2", "verdict": "proved"}
            ],
        },
    }
    if population:
        m["population"] = 345
    return m


def _section(lines):
    """The lines under "### Measured on all checks", up to the blank line before "### This audit"."""
    i, j = lines.index("### Measured on all checks"), lines.index("### This audit")
    assert lines[i + 1] == "" and lines[j - 1] == ""
    return lines[i + 2 : j - 1]


def _score():
    s = _measured()
    return dict(s, mode="subset")


@pytest.mark.parametrize("population", [True, False], ids=["with its population", "without"])
def test_the_measured_runs_section_is_its_mode_headline_three_tables_and_survivors(population):
    m = _measured(population)
    got = _section(mutation.markdown(_score(), m))
    command = mutation.MEASURE_COMMAND
    first = (
        "Mutants: sample 12 seed 3, drawn uniformly from every site of every operator in every check"
        f" ({345 if population else '?'} mutants), by `{command}`; committed in"
        " [`transcription-mutants/`](transcription-mutants/README.md) (per claim, per operator, every list), not"
        " re-run by `wheelbot-cas verify`."
    )
    assert got[0] == first
    assert got[1:4] == ["", mutation._headline(m), ""]
    origin = ["| origin | killed | survived | equivalent | score |", "|---|---|---|---|---|"]
    origin += ["| printed | 7 | 2 | 1 | 77.8 % |", "| lemma | 2 | 0 | 0 | 100.0 % |"]
    kind = ["| checks | killed | survived | equivalent | score |", "|---|---|---|---|---|"]
    kind += ["| identity | 5 | 1 | 1 | 83.3 % |", "| inequality | 4 | 1 | 0 | 80.0 % |"]
    operator = ["| operator | killed | survived | equivalent | score |", "|---|---|---|---|---|"]
    operator += ["| neg | 3 | 0 | 0 | 100.0 % |", "| twice | 3 | 1 | 0 | 75.0 % |", "| power | 2 | 1 | 1 | 66.7 % |"]
    operator += ["| swap | 1 | 0 | 0 | 100.0 % |"]
    survived = [
        "",
        "Survived (the claim's checker did not refute them): 2:",
        "",
        "- `eq10#0` (printed) twice at mul@3 — proved",
        "- `eq10#1` (printed) power at pow@1 — holds",
    ]
    assert got[4:] == [*origin, "", *kind, "", *operator, *survived]  # the equivalent list is not quoted here


def test_without_a_measured_run_the_section_says_how_to_make_one():
    got = _section(mutation.markdown(_score(), None))
    assert got == [
        f"No measured run beside this sheet (`{mutation.MEASURE_COMMAND} --out-dir <folder>/transcription-mutants`)."
    ]


def test_the_committed_runs_section_quotes_its_mode_population_and_every_survivor():
    m = json.loads((SYMBOLIC / mutation.MEASURED / "score.json").read_text())
    assert mutation.load_measured(SYMBOLIC) == m
    got = _section(mutation.markdown(_score(), m))
    assert got[0].startswith(f"Mutants: {m['mode']}, drawn uniformly from every site of every operator in every check")
    assert f"({m['population']} mutants)" in got[0]
    rows = m["lists"].get("survived", [])
    listed = [line for line in got if line.startswith("- `")]
    assert len(listed) == len(rows)
    assert all(f"`{r['check']}` ({r['origin']})" in s for r, s in zip(rows, listed, strict=True))
