"""The page of a measured transcription-mutant run (verify/mutation.py ``measured_markdown``), read back in parts.

Issue 17 item 5: the page is written only by ``tools/transcription_mutants.py`` (its output is committed), so no
selected test rendered it. Here the committed run's score (an input, not compared as text) is rendered and the
page is checked for its parts in order: the title, the method, the mode sentence, the headline, one table per
grouping (origin, checks, operator, claim) and the lists; and the mode sentence follows the score's mode.
"""

import copy
from pathlib import Path

from wheelbot_cas.verify import mutation

ROOT = Path(__file__).resolve().parents[2]


def test_measured_page_has_its_parts_in_order():
    score = mutation.load_measured(ROOT / "symbolic")
    assert score is not None
    lines = mutation.measured_markdown(score)
    assert lines[0] == "# Mutation score of the printed formulas' transcriptions: a measured run"
    assert lines[1] == ""
    n = len(mutation._METHOD)
    assert lines[2 : 2 + n] == mutation._METHOD
    assert lines[2 + n] == ""
    assert lines[3 + n] == (
        f"Mutants: {score['mode']} (of every site of every operator in every check; a uniform random sample when"
        " the mode says so, its interval the 95 % Wilson score interval of killed / (killed + survived))."
    )
    assert lines[4 + n] == "" and lines[5 + n] == mutation._headline(score) and lines[6 + n] == ""
    rest = lines[7 + n :]
    parts = [("origin", "per_origin"), ("checks", "per_kind"), ("operator", "per_operator"), ("claim", "per_claim")]
    for k, (title, key) in enumerate(parts):
        table = mutation._table(title, score[key])
        assert rest[: len(table)] == table
        rest = rest[len(table) :]
        if k < len(parts) - 1:
            assert rest[0] == ""
            rest = rest[1:]
    assert rest == mutation._listing(score, ("survived", "corrects", "equivalent", "true"))
    other = copy.deepcopy(score)
    other["mode"] = "every mutant"
    assert "Mutants: every mutant (of every site" in "\n".join(mutation.measured_markdown(other))
