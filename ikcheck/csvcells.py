"""CSV that a spreadsheet opens as data: one owner for every CSV row ikcheck writes.

Submission names, messages and rubric names come from other people. Two things make
such text dangerous in a CSV that a teacher opens in a spreadsheet or imports into a
grade book:

- a cell that starts with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return is read as
  a formula (CSV injection): it gets a leading ``'``, as OWASP's CSV-injection guidance
  recommends, so the spreadsheet shows it as text;
- a control character (a CR or LF in a file name) can end a row early in a naive importer
  and forge the next one: each is written as a visible escape (``\\r``, ``\\n``, ``\\t``,
  ``\\x1b``, ``\\u2028``), so every row is one line.

Numbers and booleans are written plainly (``repr`` of a float reads back exactly).
"""

from __future__ import annotations

import csv
import io
import re

__all__ = ["csv_cell", "csv_document"]

#: First characters a spreadsheet takes for the start of a formula (OWASP).
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
#: C0 and C1 controls, DEL, and the Unicode line and paragraph separators.
_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029]")
_NAMED = {"\r": "\\r", "\n": "\\n", "\t": "\\t"}


def _escape(match: re.Match) -> str:
    ch = match.group()
    if ch in _NAMED:
        return _NAMED[ch]
    return f"\\x{ord(ch):02x}" if ord(ch) < 0x100 else f"\\u{ord(ch):04x}"


def csv_cell(value) -> str:
    """One CSV cell: "" for None, ``true``/``false``, ``repr`` of a float, ``str`` of an
    int; text neutralised (a formula start prefixed with ``'``, controls escaped)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    text = str(value)
    if text.startswith(FORMULA_STARTS):
        text = "'" + text
    return _CONTROL.sub(_escape, text)


def csv_document(header, rows) -> str:
    """The CSV text (``\\n`` line ends) of ``header`` and ``rows`` (iterables of values),
    every cell through `csv_cell`."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([csv_cell(h) for h in header])
    for row in rows:
        writer.writerow([csv_cell(v) for v in row])
    return buf.getvalue()
