"""``json.dumps(payload, indent=2, allow_nan=False)``, the same text in about 0.6 of the time.

With an indent, Python's ``json`` takes its pure-Python encoder (a generator per level, a
``yield`` per token): ~15 ms for a verify report of 7,325 cases, against ~5 ms for its C
encoder without indent. ``dumps_indented`` writes the same text by a plain recursion over
the types a report holds (dict with str keys, list, tuple, str, int, float, bool, None), a
list of floats in one ``join``. Anything else (another key type, a NaN or an infinity, a
type ``json`` would refuse or convert by ``default``, a nesting too deep) hands the whole
payload to ``json.dumps``, so the text, or the error, is ``json``'s own.
"""

from __future__ import annotations

import json
from json.encoder import encode_basestring_ascii as _string

__all__ = ["dumps_indented"]

_INF = float("inf")
_FLOAT_REPR = float.__repr__
_INT_REPR = int.__repr__


class _Unusual(Exception):
    """A value the fast path leaves to ``json`` (which then encodes or refuses it)."""


def dumps_indented(payload) -> str:
    """``json.dumps(payload, indent=2, allow_nan=False)``: the same str."""
    parts: list[str] = []
    try:
        _encode(payload, "\n", parts.append)
    except (_Unusual, RecursionError):
        return json.dumps(payload, indent=2, allow_nan=False)
    return "".join(parts)


def _scalar(value) -> str | None:
    """The JSON of a str, int, float, bool or None as ``json`` writes it (None: not one)."""
    kind = type(value)
    if kind is float:
        if value != value or value == _INF or value == -_INF:
            raise _Unusual  # json: ValueError, "Out of range float values ..."
        return _FLOAT_REPR(value)
    if kind is str:
        return _string(value)
    if kind is int:
        return _INT_REPR(value)
    if value is None:
        return "null"
    if value is True:
        return "true"
    if value is False:
        return "false"
    return None


def _encode(value, pad: str, add) -> None:
    """Append the JSON of ``value`` at indentation ``pad`` ("\\n" and two spaces a level)."""
    text = _scalar(value)
    if text is not None:
        add(text)
        return
    kind = type(value)
    if kind is list or kind is tuple:
        if not value:
            add("[]")
            return
        inner = pad + "  "
        try:  # a list of floats (most of a report's numbers): one join
            floats = ("," + inner).join(map(_FLOAT_REPR, value))
        except TypeError:
            pass
        else:
            if "n" in floats:  # "nan", "inf": json refuses them
                raise _Unusual
            add("[" + inner + floats + pad + "]")
            return
        add("[")
        sep = inner
        for item in value:
            add(sep)
            sep = "," + inner
            _encode(item, inner, add)
        add(pad + "]")
    elif kind is dict:
        if not value:
            add("{}")
            return
        inner = pad + "  "
        add("{")
        sep = inner
        for key, item in value.items():
            if type(key) is not str:
                raise _Unusual  # json converts or refuses other keys
            add(sep + _string(key) + ": ")
            sep = "," + inner
            _encode(item, inner, add)
        add(pad + "}")
    else:
        raise _Unusual
