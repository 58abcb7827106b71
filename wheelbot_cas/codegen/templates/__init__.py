"""The C sources, build files and README of ``codegen/`` as template files (one concept per file).

Files ending in ``.in`` are ``str.format`` templates (literal braces doubled); the others are
copied as they are. Read on first use, never at import.
"""

from __future__ import annotations

import functools
from importlib import resources


@functools.cache
def template(name: str) -> str:
    """The text of template ``name`` (a file of this folder).

    Parameters
    ----------
    name : str
        File name, e.g. ``"CMakeLists.txt.in"``.
    """
    return (resources.files(__package__) / name).read_text(encoding="utf-8")
