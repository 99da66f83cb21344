"""The grade rubric: the weights, penalties and pass mark of the score, read from YAML.

The default ships with the package (`DEFAULT_RUBRIC`, ``ikcheck/grading/rubric.yaml``,
which documents every key); ``ikcheck grade --rubric FILE`` reads another. A rubric file
must give every key, so the file alone fixes the score it gives: every output names it
by ``name`` and by the sha256 of its bytes, and the same file reproduces a grade.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import IkcheckError
from ..model.robot import _SafeNoAliasLoader, parse_yaml

__all__ = [
    "CHECKS_ALL",
    "CHECKS_ONE",
    "DEFAULT_RUBRIC",
    "GROUPS",
    "Rubric",
    "default_rubric",
    "load_rubric",
]

#: The file of the default rubric (package data).
DEFAULT_RUBRIC = Path(__file__).with_name("rubric.yaml")
#: Case groups, in the order the score lists them (which kinds each holds: ``score.GROUP_OF``).
GROUPS = ("generic", "degenerate", "unreachable")
#: The checks weighed inside a reachable group, per ``--solutions`` mode.
CHECKS_ALL = ("configurations", "original", "rows", "duplicates")
CHECKS_ONE = ("solved", "rows", "original")
#: A rubric file is a few hundred bytes; anything far larger is not one.
MAX_RUBRIC_BYTES = 64 * 1024
_KEYS = (
    "name",
    "groups",
    "checks",
    "checks_one",
    "wrong_row_cost",
    "penalty",
    "pass_mark",
    "notes_count",
)


class _RubricLoader(_SafeNoAliasLoader):
    file_kind = "a rubric file"
    max_depth = 4
    max_nodes = 200


@dataclass(frozen=True)
class Rubric:
    """A parsed rubric: weights (any scale: the score normalises them), penalties in points.

    ``groups`` {group: weight} over `GROUPS`; ``checks`` / ``checks_one`` {check: weight}
    over `CHECKS_ALL` / `CHECKS_ONE`; ``wrong_row_cost`` how many missing configurations
    (unsolved poses with --solutions one) a wrong row costs; ``per_call`` points off per
    crash, timeout or invalid output, at most ``max_penalty`` in all; ``pass_mark``
    (0-100) or None (verify's verdict decides); ``notes_count``; ``sha256`` of the file's
    bytes; ``path`` where it was read.
    """

    name: str
    groups: dict
    checks: dict
    checks_one: dict
    wrong_row_cost: float
    per_call: float
    max_penalty: float
    pass_mark: float | None
    notes_count: bool
    sha256: str
    path: str

    def label(self) -> dict:
        """How outputs name the rubric: ``{"name", "sha256"}`` (no path: it is machine-bound)."""
        return {"name": self.name, "sha256": self.sha256}

    def short(self) -> str:
        """One line: ``ikcheck default (sha256 1a2b3c4d5e6f)``."""
        return f"{self.name} (sha256 {self.sha256[:12]})"


def _number(where: str, key: str, value, lo: float = 0.0, hi: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise IkcheckError(f"{where}: {key}: expected a number, found {value!r}")
    if not lo <= value <= hi:
        span = f"from {lo:g} to {hi:g}" if math.isfinite(hi) else f">= {lo:g}"
        raise IkcheckError(f"{where}: {key}: expected a number {span}, found {value!r}")
    return float(value)


def _mapping(where: str, key: str, value, names: tuple[str, ...]) -> dict:
    """``{name: weight}`` with exactly ``names`` as keys, weights >= 0, some > 0."""
    if not isinstance(value, dict):
        raise IkcheckError(f"{where}: {key}: expected a mapping of {', '.join(names)}")
    unknown = [str(k) for k in value if k not in names]
    if unknown:
        raise IkcheckError(
            f"{where}: {key}: unknown key {unknown[0]!r} (expected {', '.join(names)})"
        )
    missing = [n for n in names if n not in value]
    if missing:
        raise IkcheckError(f"{where}: {key}: missing key {missing[0]!r}")
    weights = {n: _number(where, f"{key}.{n}", value[n]) for n in names}
    if not any(weights.values()):
        raise IkcheckError(f"{where}: {key}: every weight is 0 (at least one must be > 0)")
    return weights


def rubric_from_dict(data, where: str, sha256: str = "") -> Rubric:
    """A `Rubric` from the parsed YAML ``data``; `IkcheckError` naming ``where`` and the key."""
    if not isinstance(data, dict):
        raise IkcheckError(f"{where}: expected a mapping with keys {', '.join(_KEYS)}")
    unknown = [str(k) for k in data if k not in _KEYS]
    if unknown:
        raise IkcheckError(f"{where}: unknown key {unknown[0]!r} (expected {', '.join(_KEYS)})")
    missing = [k for k in _KEYS if k not in data]
    if missing:
        raise IkcheckError(f"{where}: missing key {missing[0]!r}")
    name = data["name"]
    if not isinstance(name, str) or not name.strip() or len(name) > 200:
        raise IkcheckError(f"{where}: name: expected a non-empty string, found {name!r}")
    penalty = data["penalty"]
    if not isinstance(penalty, dict) or set(penalty) != {"per_call", "max"}:
        raise IkcheckError(f"{where}: penalty: expected a mapping with keys per_call, max")
    pass_mark = data["pass_mark"]
    if pass_mark is not None:
        pass_mark = _number(where, "pass_mark", pass_mark, 0.0, 100.0)
    if not isinstance(data["notes_count"], bool):
        raise IkcheckError(f"{where}: notes_count: expected true or false")
    return Rubric(
        name=" ".join(name.split()),  # one line in every output
        groups=_mapping(where, "groups", data["groups"], GROUPS),
        checks=_mapping(where, "checks", data["checks"], CHECKS_ALL),
        checks_one=_mapping(where, "checks_one", data["checks_one"], CHECKS_ONE),
        wrong_row_cost=_number(where, "wrong_row_cost", data["wrong_row_cost"], 0.0, 100.0),
        per_call=_number(where, "penalty.per_call", penalty["per_call"], 0.0, 100.0),
        max_penalty=_number(where, "penalty.max", penalty["max"], 0.0, 100.0),
        pass_mark=pass_mark,
        notes_count=data["notes_count"],
        sha256=sha256,
        path=where,
    )


def load_rubric(path=None) -> Rubric:
    """The rubric in the YAML file ``path`` (default `DEFAULT_RUBRIC`).

    Raises `IkcheckError` (one line: file, key, expected, found) for a file that cannot be
    read or is not a valid rubric."""
    where = str(path if path is not None else DEFAULT_RUBRIC)
    try:
        with open(where, "rb") as fh:
            raw = fh.read(MAX_RUBRIC_BYTES + 1)
    except OSError as exc:
        raise IkcheckError(f"{where}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_RUBRIC_BYTES:
        raise IkcheckError(f"{where}: file is over {MAX_RUBRIC_BYTES} bytes: not a rubric file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise IkcheckError(f"{where}: not a text file (expected UTF-8 YAML)") from None
    data = parse_yaml(text, where, _RubricLoader)
    return rubric_from_dict(data, where, hashlib.sha256(raw).hexdigest())


_DEFAULT: list[Rubric] = []


def default_rubric() -> Rubric:
    """The default rubric, read once."""
    if not _DEFAULT:
        _DEFAULT.append(load_rubric())
    return _DEFAULT[0]
