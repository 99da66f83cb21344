"""Which ikcheck a benchmark measures: an installed package or a source checkout.

Every interpreter start of a grade or verify run imports ikcheck's modules (the grader,
the template, a grading worker) or loads some by path (the tested code's worker: worker.py,
confine.py). With ``.pyc`` files next to them (``pip install .`` writes them) that is a
read; without (a source checkout on a machine with ``PYTHONDONTWRITEBYTECODE=1``, as this
one) every module is compiled again at every start: about 0.1 s of CPU per interpreter
for ikcheck's own modules. A figure means little without saying which it is.
"""

from __future__ import annotations

import importlib.util
import os
import sys

import ikcheck


def describe() -> str:
    """One line: where ikcheck comes from and whether its modules are compiled once."""
    where = os.path.dirname(ikcheck.__file__)
    cached = os.path.exists(importlib.util.cache_from_source(ikcheck.__file__))
    site = any(where.startswith(p) for p in sys.path if p.endswith("-packages"))
    kind = "installed package" if site else "source checkout"
    if cached:
        how = "its .pyc files are read at each start"
    elif sys.flags.dont_write_bytecode:
        how = "no .pyc (PYTHONDONTWRITEBYTECODE): every module compiled at each start"
    else:
        how = "no .pyc yet (the first start writes them)"
    return f"ikcheck: {where} ({kind}; {how})"
