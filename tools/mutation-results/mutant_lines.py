"""The source lines each mutant of a mutmut 3.8.1 mutants/ tree changes (session 17).

mutmut writes, per source file, the original function as ``x_<name>__mutmut_orig`` and each mutant as
``x_<name>__mutmut_<k>`` (methods ``xǁ<Class>ǁ<name>__mutmut_<k>``) with their line spans in ``<file>.py.spans``.
A mutant's changed lines are the lines where its text differs from the original's (the function's own name
aside), placed on the source file by the offset from the ``def`` line, whose number in the source comes from the
source's AST. The source must be the code the tree was generated from (session 17's tree: verify/ of ab70ce8 …
6f95643); every original function is compared with the source line for line, and a mismatch is refused.

usage: python tools/mutation-results/mutant_lines.py MUTANTS_TREE SOURCE_ROOT LAYER OUT.json
       e.g. /tmp/mut-s17/mutants /work/main verify /tmp/s17/mutlines.json
       OUT.json: {mutant name: [source file relative to SOURCE_ROOT, [changed lines]]}
"""

import ast
import json
import pathlib
import sys

if len(sys.argv) != 5:
    sys.exit(__doc__.split("usage: ")[1])
tree, source, layer, out_path = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), sys.argv[3], sys.argv[4]


def def_lines(src: str) -> dict:
    """Function name as mutmut mangles it (``name``, ``ǁClassǁname``) → the line of its ``def``."""
    defs = {}

    def walk(node, prefix):
        for ch in ast.iter_child_nodes(node):
            if isinstance(ch, ast.FunctionDef | ast.AsyncFunctionDef):
                defs[prefix + ch.name] = ch.lineno
            if isinstance(ch, ast.ClassDef):
                walk(ch, prefix + "ǁ" + ch.name + "ǁ")

    walk(ast.parse(src), "")
    return defs


out = {}
for spans_f in sorted((tree / "wheelbot_cas" / layer).rglob("*.py.spans")):
    mfile = spans_f.with_suffix("")
    rel = mfile.relative_to(tree)
    mlines = mfile.read_text().splitlines()
    spans = json.loads(spans_f.read_text())["spans"]
    src_lines = (source / rel).read_text().splitlines()
    defs = def_lines("\n".join(src_lines))
    checked = set()
    module = str(rel)[:-3].replace("/", ".").removesuffix(".__init__")
    for key, (a, b) in spans.items():
        if key.endswith("__mutmut_orig"):
            continue
        base = key.rsplit("__mutmut_", 1)[0]
        a0, b0 = spans[base + "__mutmut_orig"]
        name = base[2:] if base.startswith("x_") else base[1:]
        orig, mut = mlines[a0 - 1 : b0], mlines[a - 1 : b]
        k0 = next(j for j, t in enumerate(orig) if base + "__mutmut_orig(" in t)
        if base not in checked:  # the source must be the code the tree was generated from, line for line
            plain = name.rsplit("ǁ", 1)[-1]
            for i, t in enumerate(orig[k0:]):
                at = defs[name] + i
                if at > len(src_lines) or t.replace(base + "__mutmut_orig", plain) != src_lines[at - 1]:
                    sys.exit(
                        f"mutant_lines: {source / rel}:{at} is not line {i + 1} of {name} in {mfile}: "
                        "the source is not the code the mutants were generated from"
                    )
            checked.add(base)
        diff = [
            i
            for i in range(min(len(orig), len(mut)))
            if orig[i].replace(base + "__mutmut_orig", "") != mut[i].replace(key, "")
        ]
        if not diff and len(orig) != len(mut):
            diff = [min(len(orig), len(mut))]
        if not diff:
            sys.exit(f"mutant_lines: {module}.{key} does not differ from its original")
        out[f"{module}.{key}"] = [str(rel), sorted({defs[name] + i - k0 for i in diff})]
json.dump(out, open(out_path, "w"))
print(f"{len(out)} mutants of wheelbot_cas/{layer} -> {out_path}")
