"""``cli.json_text.dumps_indented``: the text of ``json.dumps(x, indent=2, allow_nan=False)``,
or its error, on generated payloads and on real reports."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ikcheck
from ikcheck.cli import json_text
from ikcheck.cli.json_text import dumps_indented
from ikcheck.verification.report import deterministic


def json_text_of(payload):
    """(text, None) or (None, the error's type and message) of ``json.dumps``."""
    try:
        return json.dumps(payload, indent=2, allow_nan=False), None
    except (TypeError, ValueError, RecursionError) as exc:
        return None, (type(exc), str(exc))


def ours(payload):
    try:
        return dumps_indented(payload), None
    except (TypeError, ValueError, RecursionError) as exc:
        return None, (type(exc), str(exc))


scalars = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats()  # NaN and infinities included: json refuses them
    | st.text()
    | st.sampled_from([np.float64(1.5), np.str_("x"), np.int64(3), np.bool_(True), -0.0])
)
keys = st.text() | st.integers() | st.floats() | st.booleans() | st.none()
payloads = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=5)
    | st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=6)
    | st.tuples(inner, inner)
    | st.dictionaries(keys, inner, max_size=5)
    | st.dictionaries(st.text(), inner, max_size=5),
    max_leaves=40,
)


@settings(max_examples=400, deadline=None)
@given(payloads)
def test_the_same_text_or_the_same_error_as_json(payload):
    assert ours(payload) == json_text_of(payload)


@pytest.mark.parametrize(
    "payload",
    [[], {}, [[]], {"a": {}}, [1.0, math.nan], {"x": [math.inf]}, [1e-05, 1e300, -0.0, 5e-324],
     {"a": [1.0, 2], "b": [True, 1.0]}, "é\u2028\x00", [[1.0, 2.0], [3.0, 4.0]]],
)  # fmt: skip
def test_edge_cases(payload):
    assert ours(payload) == json_text_of(payload)


def test_a_deep_nesting_is_jsons_business():
    payload = current = []
    for _ in range(5000):
        current.append([])
        current = current[0]
    assert ours(payload) == json_text_of(payload)


def test_a_verify_report_takes_the_fast_path(monkeypatch):
    target = str(Path(__file__).parent.parent / "samples" / "buggy_atan.py")
    report = deterministic(ikcheck.verify("puma560", target, samples=2))
    expected = json_text_of(report)[0]
    monkeypatch.setattr(json_text, "json", None)  # the fallback would fail
    assert dumps_indented(report) == expected
