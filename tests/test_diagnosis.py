"""The diagnosis (verification/diagnosis.py): it names the defect of every buggy sample,
and shows in the tables, the JSON, the HTML page, grade's reason and ``--case N``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import ikcheck
from ikcheck.model.angles import wrap_angle
from ikcheck.verification.diagnosis import SAME_TOL, joint_pattern, joint_patterns

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"

#: Each buggy sample and what its diagnosis must say: (robot, summary words, headline words).
DEFECTS = {
    "buggy_atan": ("puma560", ["q1 differs by pi"], ["atan2"]),
    "buggy_duplicates": ("puma560", ["returned twice"], ["duplicate rows"]),
    "buggy_elbow_sign": ("puma560", ["q3 < 0"], ["q3 loses its sign", "sign flipped"]),
    "buggy_missing_flip": ("puma560", ["'flip' configurations are not returned"], ["q5 < 0"]),
    "buggy_singularity": ("puma560", ["NaN", "q5 = 0"], ["invalid output", "q5 = 0"]),
    "buggy_unreachable": ("puma560", ["no reach test"], ["reach test"]),
    "ur5/buggy_ur5_q6_sign": ("ur5", ["q6 has its sign flipped"], ["wrong sign"]),
    "ur5/buggy_ur5_shoulder": ("ur5", ["'left' configurations are not returned"], ["never"]),
    "ur5/buggy_ur5_wrist_sign": ("ur5", ["'wrist-down' configurations are not"], ["q5 < 0"]),
}


def test_every_buggy_sample_has_a_diagnosis_test():
    found = {str(p.relative_to(SAMPLES))[:-3] for p in SAMPLES.rglob("buggy_*.py")}
    assert found == set(DEFECTS)


@pytest.fixture(scope="module")
def reports():
    return {}


def _report(reports, name):
    if name not in reports:
        robot = DEFECTS[name][0]
        reports[name] = ikcheck.verify(robot, str(SAMPLES / f"{name}.py"), samples=3)
    return reports[name]


@pytest.mark.parametrize("name", sorted(DEFECTS))
def test_the_diagnosis_names_the_defect_of_each_buggy_sample(reports, name):
    d = _report(reports, name)["diagnosis"]
    _, summary_words, headline_words = DEFECTS[name]
    for word in summary_words:
        assert word in d["summary"], (name, d["summary"])
    for word in headline_words:
        assert word in d["headline"], (name, d["headline"])


def test_the_fields_behind_the_atan_headline(reports):
    d = _report(reports, "buggy_atan")["diagnosis"]
    q1 = next(j for j in d["wrong_rows"]["joints"] if j["joint"] == "q1")
    assert q1["by"] == "pi" and q1["by_percent"] >= 98
    assert d["configurations"] and all(c["wrong"] > 0 for c in d["configurations"])


def test_sign_patterns_of_the_missing_flip_and_the_elbow_sign(reports):
    flip = _report(reports, "buggy_missing_flip")["diagnosis"]
    assert {"joint": "q5", "sign": "< 0", "what": "cases missing the original"}.items() <= next(
        s for s in flip["signs"] if s["joint"] == "q5"
    ).items()
    assert [w["word"] for w in flip["missing_words"]] == ["flip"]
    elbow = _report(reports, "buggy_elbow_sign")["diagnosis"]
    failing = [s for s in elbow["signs"] if s["what"] == "failing cases"]
    assert failing and failing[0]["joint"] == "q3" and failing[0]["sign"] == "< 0"


def test_a_passing_run_has_an_empty_diagnosis():
    report = ikcheck.verify("puma560", str(SAMPLES / "puma560_ik.py"), samples=1)
    d = report["diagnosis"]
    assert report["passed"] and d["headline"] == "" and d["configurations"] == []


def test_crashes_name_the_most_common_exception_with_file_and_line(tmp_path):
    path = tmp_path / "crashes.py"
    path.write_text(
        "def helper(x):\n    return 1 / x\n\n\ndef ik(T):\n"
        "    if abs(T[0, 3]) > 1e-3:\n        return helper(0)\n    raise KeyError('k')\n"
    )
    report = ikcheck.verify("puma560", str(path), samples=1)
    d = report["diagnosis"]
    top = d["calls"]["crash"][0]
    assert top["where"] == "crashes.py:2 in helper" and top["message"].startswith(
        "ZeroDivisionError"
    )
    assert top["count"] == max(m["count"] for m in d["calls"]["crash"])
    assert "crashed" in d["headline"] and "crashes.py:2" in d["headline"]


def test_joint_pattern_tells_pi_sign_and_other_apart():
    rev = np.ones(6, bool)
    ref = np.array([0.5, 1.0, -0.7, 2.0, 0.0, np.pi])
    row = ref.copy()
    row[0] += np.pi
    row[3] = -ref[3]
    row[1] += 0.3
    row[4] = -ref[4]  # 0 negated is 0: the same
    assert joint_pattern(row, ref, rev) == ["pi", "other", "same", "sign", "same", "same"]


def _pattern_one_by_one(row, ref, revolute) -> list[str]:
    """The rule of ``joint_pattern`` joint by joint, in plain Python floats."""
    out = []
    for j, (x, r) in enumerate(zip(row.tolist(), ref.tolist())):

        def diff(a, b, j=j):
            d = a - b
            return float(wrap_angle(np.float64(d))) if revolute[j] else d

        d = diff(x, r)
        if abs(d) <= SAME_TOL:
            out.append("same")
        elif revolute[j] and abs(abs(d) - np.pi) <= SAME_TOL:
            out.append("pi")
        elif abs(diff(x, -r)) <= SAME_TOL and not abs(diff(r, -r)) <= SAME_TOL:
            out.append("sign")
        else:
            out.append("other")
    return out


def test_joint_patterns_of_many_rows_are_each_rows_own():
    """The batched classes (the diagnosis of 30,000 wrong rows at once) are those of each
    row alone, joint by joint: around every class's edge (pi, a negated value, 0 and pi
    in the reference, SAME_TOL away), on revolute and prismatic joints, NaN."""
    rng = np.random.default_rng(11)
    m, rev = 4000, np.array([True, True, False, True, True, True])
    ref = rng.uniform(-np.pi, np.pi, (m, 6))
    ref[rng.random((m, 6)) < 0.1] = 0.0
    ref[rng.random((m, 6)) < 0.05] = np.pi
    choice = rng.integers(0, 5, (m, 6))
    row = np.select(
        [choice == 0, choice == 1, choice == 2, choice == 3],
        [ref, ref + np.pi, -ref, ref + 2 * np.pi],
        ref + rng.uniform(-1, 1, (m, 6)),
    )
    row += rng.choice([0.0, 0.5, 0.99, 1.01, 2.0], (m, 6)) * SAME_TOL * rng.choice([-1, 1], (m, 6))
    row[rng.random((m, 6)) < 0.01] = np.nan
    codes = joint_patterns(row, ref, rev)
    words = ("same", "pi", "sign", "other")
    for i in range(m):
        want = _pattern_one_by_one(row[i], ref[i], rev)
        assert [words[k] for k in codes[i]] == want == joint_pattern(row[i], ref[i], rev), i
    assert {"same", "pi", "sign", "other"} <= {w for k in codes.ravel() for w in [words[k]]}


def test_patterns_are_counted_as_row_by_row():
    """The wrong rows' patterns counted at once: the same counts in the same order as a
    count row by row, so ``most_common`` breaks ties the same way."""
    from collections import Counter

    from ikcheck.verification.diagnosis import PATTERN_WORDS, _pattern_counts

    rng = np.random.default_rng(12)
    names = [f"q{j + 1}" for j in range(6)]
    for m in (0, 1, 7, 3000):
        codes = rng.choice(4, (m, 6), p=[0.7, 0.1, 0.1, 0.1])
        codes[rng.random(m) < 0.3] = 0
        want: Counter = Counter()
        for row in codes.tolist():
            want[", ".join(f"{names[j]} {PATTERN_WORDS[w]}" for j, w in enumerate(row) if w)] += 1
        got = _pattern_counts(codes, names)
        assert list(got.items()) == list(want.items())
        assert got.most_common(5) == want.most_common(5)


def test_the_diagnosis_shows_in_the_tables_the_html_and_grade(invoke, tmp_path):
    html, js = tmp_path / "d.html", tmp_path / "d.json"
    atan = str(SAMPLES / "buggy_atan.py")
    result = invoke(
        "verify", "puma560", "--ik", atan, "--samples", "2", "--html", str(html), "--json", str(js)
    )
    assert result.exit_code == 1
    report = json.loads(js.read_text())
    assert "Diagnosis:" in result.stdout and "Failures by configuration" in result.stdout
    assert "--case" in result.stdout
    page = html.read_text()
    assert 'id="diagnosis-headline"' in page and "q1 differs by pi" in page
    assert f"(--case {report['failures'][0]['case']} reruns it)" in page
    from ikcheck.grading.results import reason

    assert "likely: q1 differs by pi" in reason(report)


def test_case_n_reruns_one_case_side_by_side(invoke, tmp_path):
    atan = str(SAMPLES / "buggy_atan.py")
    js = tmp_path / "all.json"
    invoke("verify", "puma560", "--ik", atan, "--samples", "1", "--json", str(js))
    first = json.loads(js.read_text())["failures"][0]
    n = first["case"]
    one = tmp_path / "one.json"
    result = invoke(
        "verify", "puma560", "--ik", atan, "--samples", "1", "--case", str(n), "--json", str(one)
    )
    assert result.exit_code == 1, result.output
    assert f"case {n} (" in result.stdout and "ref [" in result.stdout and "IK  [" in result.stdout
    view = json.loads(one.read_text())["case"]
    assert view["case"] == n and view["failed"] and np.allclose(view["pose"], first["pose"])
    assert {r["config"] for r in view["reference"]} >= {m["config"] for m in first["missing"]}
    assert any("pi" in r["pattern"] for r in view["returned"] if r["wrong"])
    bad = invoke("verify", "puma560", "--ik", atan, "--samples", "1", "--case", "100000")
    assert bad.exit_code == 2 and "Error: case must be below" in bad.output



def _shared_words_row_by_row(names, background):
    """The words rule counted row by row (what ``_shared_words`` weighs by distinct name)."""
    from collections import Counter

    from ikcheck.verification.diagnosis import BACKGROUND, CONCENTRATED, _pct

    split, back = [n.split() for n in names], [b.split() for b in background]
    out = []
    for pos in range(min(len(s) for s in split)):
        word, count = Counter(s[pos] for s in split).most_common(1)[0]
        base = [b for b in back if len(b) > pos]
        share = sum(b[pos] == word for b in base) / len(base) if base else 1.0
        if count / len(split) >= CONCENTRATED and share < BACKGROUND:
            out.append({"word": word, "percent": _pct(count, len(split))})
    return out


def test_shared_words_equal_counting_row_by_row():
    from ikcheck.verification.diagnosis import _shared_words

    rng = np.random.default_rng(5)
    words = [["front", "back"], ["up", "down"], ["flip", "noflip"], ["#1", "#2"]]
    pool = [" ".join(w[rng.integers(2)] for w in words[: rng.integers(2, 5)]) for _ in range(40)]
    found = 0
    for trial in range(300):
        concentrated = rng.random() < 0.5  # nearly all one name, else mixtures and ties
        names = [
            pool[0] if concentrated and rng.random() < 0.95 else pool[rng.integers(len(pool))]
            for _ in range(int(rng.integers(1, 60)))
        ]
        background = names + [pool[rng.integers(len(pool))] for _ in range(rng.integers(200))]
        want = _shared_words_row_by_row(names, background)
        found += bool(want)
        assert _shared_words(names, background) == want, trial
    assert found > 50  # the rule fired often enough to be tested
