"""Text from untrusted sources made safe to show: submission names, messages, output.

A submission's file name and whatever its code prints or raises reach ikcheck's terminal
table, its stderr lines and its HTML pages. A carriage return there rewrites the line
shown, an escape sequence (``ESC [ 2 J``, ``ESC ] 52``) clears or retitles the terminal
or writes the clipboard, a right-to-left override (U+202E) shows a name backwards, and a
file name that is not UTF-8 holds surrogates that no UTF-8 output can encode. `printable`
writes every such character as a visible escape instead; JSON keeps the text as it is
(its own escaping is exact), CSV cells are the business of ``grading/results.py``.
"""

from __future__ import annotations

__all__ = ["from_file_name", "printable"]

_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escape(c: str) -> str:
    o = ord(c)
    if c in _NAMED:
        return _NAMED[c]
    if 0xDC80 <= o <= 0xDCFF:  # a byte of an undecodable file name (surrogateescape)
        return f"\\x{o - 0xDC00:02x}"
    if o < 0x100:
        return f"\\x{o:02x}"
    return f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}"


def printable(text: str, *, newlines: bool = False) -> str:
    """``text`` with each character that ``str.isprintable`` refuses written as a Python
    escape: control characters (``\\r``, ``\\x1b``, ``\\x07``), format characters
    (``\\u202e``), unpaired surrogates (``\\xff`` for an undecodable byte); ``newlines``
    keeps line breaks as they are. Printable text comes back unchanged.

    >>> printable("eve\\r\\x1b[2Jbob")
    'eve\\\\r\\\\x1b[2Jbob'
    """
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() or (newlines and c == "\n") else _escape(c) for c in text)


def from_file_name(name: str) -> str:
    """A file name as text: each byte that is not UTF-8 (a surrogate of ``os.fsdecode``)
    written as ``\\xNN``, so the name can be written as UTF-8 anywhere (JSON, CSV, HTML);
    everything else kept as it is (``printable`` is for showing it)."""
    if not any(0xDC80 <= ord(c) <= 0xDCFF for c in name):
        return name
    return "".join(_escape(c) if 0xDC80 <= ord(c) <= 0xDCFF else c for c in name)
