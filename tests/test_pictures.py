"""HTML reports (verify --html, grade --html) read back with a real HTML parser, and plots."""

from __future__ import annotations

import json
import re
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from ikcheck.model.kinematics import fk, fk_frames
from ikcheck.model.robot import load_robot
from ikcheck.pictures.classpage import INDEX, grade_pages, page_names
from ikcheck.pictures.html import MAX_DRAWN_CASES, verify_page
from ikcheck.pictures.sticks import stick, view_of
from ikcheck.verification.checks import COUNTERS

ROOT = Path(__file__).resolve().parent.parent
BUGGY = str(ROOT / "samples" / "buggy_elbow_sign.py")
GOOD = str(ROOT / "samples" / "puma560_ik.py")
FAST = ("--samples", "2")
POSE = ("--xyz", "0.5", "-0.2", "0.3", "--rpy", "0", "90", "0")


class Page(HTMLParser):
    """Every element as (tag, attrs, text inside it), in document order."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.elements: list[list] = []
        self._open: list[list] = []
        self.feed(text)
        self.close()
        assert not self._open, f"unclosed elements: {[e[0] for e in self._open]}"

    VOID = {"meta", "br", "img", "input", "link", "hr"}

    def handle_starttag(self, tag, attrs):
        el = [tag, dict(attrs), ""]
        self.elements.append(el)
        if tag not in self.VOID:
            self._open.append(el)

    def handle_startendtag(self, tag, attrs):
        self.elements.append([tag, dict(attrs), ""])

    def handle_endtag(self, tag):
        assert self._open and self._open[-1][0] == tag, f"</{tag}> closes {self._open[-1:]}"
        self._open.pop()

    def handle_data(self, data):
        for el in self._open:
            el[2] += data

    def find(self, tag=None, **attrs) -> list[list]:
        """Elements with ``tag`` whose attributes include ``attrs`` (class_ for class)."""
        want = {k.rstrip("_").replace("_", "-"): v for k, v in attrs.items()}
        out = []
        for el in self.elements:
            if tag is not None and el[0] != tag:
                continue
            if all(
                (v in el[1].get(k, "").split()) if k == "class" else el[1].get(k) == v
                for k, v in want.items()
            ):
                out.append(el)
        return out


@pytest.fixture(scope="module")
def buggy_run(tmp_path_factory):
    """verify --html and --json of the elbow-sign bug, twice (same seed)."""
    from click.testing import CliRunner

    from ikcheck.cli import main

    folder = tmp_path_factory.mktemp("verify_html")
    out = {}
    for k in ("a", "b"):
        args = ["verify", "puma560", "--ik", BUGGY, *FAST, "--json", str(folder / f"{k}.json")]
        args += ["--html", str(folder / f"{k}.html")]
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 1, result.output
        out[k] = (folder / f"{k}.html").read_text(encoding="utf-8")
    report = json.loads((folder / "a.json").read_text(encoding="utf-8"))
    return report, out["a"], out["b"]


def test_verify_page_shows_verdict_counters_checks_and_every_failing_case(buggy_run):
    report, text, _ = buggy_run
    page = Page(text)
    (verdict,) = page.find(id="verdict")
    assert verdict[2] == "FAILED" and not report["passed"]
    for key, value in report["totals"].items():
        (tile,) = page.find("div", data_counter=key)
        assert str(value) in tile[2]
    rows = [el for el in page.elements if el[0] == "tr" and "data-check" in el[1]]
    assert [r[1]["data-check"] for r in rows] == [c["check"] for c in report["checks"]]
    for row, check in zip(rows, report["checks"]):
        assert f"{check['cases']}{check['failures']}" in row[2]
    cases = [el for el in page.elements if el[0] == "section" and "data-case" in el[1]]
    assert [int(c[1]["data-case"]) for c in cases] == [f["case"] for f in report["failures"]]
    assert report["failures"], "the elbow-sign bug must fail somewhere"
    for section, f in zip(cases, report["failures"]):
        for problem in f["problems"]:
            assert problem in section[2]
        for m in f["missing"]:
            assert f"missing: {m['config']}" in section[2]
    # The first cases are drawn: expected, each missing configuration, each returned one.
    drawings = page.find("svg", class_="drawing")
    first = report["failures"][: min(MAX_DRAWN_CASES, len(report["failures"]))]
    expected = sum(
        (f["q"] is not None) + min(len(f["missing"]), 8) + min(len(f["solutions"]), 8)
        for f in first
    )
    assert len(drawings) == expected
    assert "returned 1 (wrong)" in text
    # No script in a verify page, no external resource.
    assert not page.find("script") and not page.find("link") and not page.find("img")
    assert "http://" not in text.replace("http://www.w3.org/2000/svg", "")


def test_quadrant_map_has_64_cells_with_the_json_numbers(buggy_run):
    report, text, _ = buggy_run
    page = Page(text)
    (qmap,) = page.find("svg", class_="quadrants")
    cells = page.find("g", class_="cell")
    assert len(cells) == 64 == 2 ** len(report["quadrants"][0]["signs"])
    by_signs = {c[1]["data-signs"]: c for c in cells}
    assert len(by_signs) == 64
    for q in report["quadrants"]:
        cell = by_signs[q["signs"]]
        assert (int(cell[1]["data-cases"]), int(cell[1]["data-failures"])) == (
            q["cases"],
            q["failures"],
        )
        assert f"{q['failures']} of {q['cases']} cases fail" in cell[2]  # the tooltip
        assert f"{q['failures']}/{q['cases']}" in cell[2]  # the label
    charts = page.find("figure", class_="errors")
    assert [c[1]["data-error"] for c in charts] == ["translation", "rotation"]
    bars = page.find("rect", class_="bar")
    hist = report["error_histogram"]
    counts = [int(b[1]["data-count"]) for b in bars]
    assert counts == hist["translation"] + hist["rotation"]
    assert (
        sum(hist["translation"]) == report["totals"]["solutions"] - hist["translation_not_finite"]
    )
    assert len(page.find("line", class_="marker")) == 2  # the tolerances


def test_same_seed_same_bytes_and_no_timing_unless_asked(buggy_run, invoke, tmp_path):
    report, first, second = buggy_run
    assert first == second
    assert 'id="timing"' not in first
    result = invoke(
        "verify",
        "puma560",
        "--ik",
        GOOD,
        "--samples",
        "1",
        "--html",
        str(tmp_path / "t.html"),
        "--html-timing",
    )
    assert result.exit_code == 0, result.output
    timed = Page((tmp_path / "t.html").read_text(encoding="utf-8"))
    assert timed.find("h2", id="timing")
    assert timed.find(id="verdict")[0][2] == "PASSED"
    (command,) = timed.find("pre", id="command-line")
    assert command[2].startswith("ikcheck verify puma560 --ik ") and "--samples 1" in command[2]


def _hostile_report() -> dict:
    """A small report whose every text is markup."""
    bad = '<script>alert("x")</script>&amp;'
    robot = load_robot("puma560")
    q = [0.1, 0.2, -0.3, 0.4, 0.5, 0.6]
    return {
        "robot": bad,
        "passed": False,
        "seed": 0,
        "tolerances": {"translation": 1e-6, "rotation": 1e-6},
        "totals": {"cases": 1, "solutions": 1, **dict.fromkeys(COUNTERS, 0), "crashes": 1},
        "quadrants": [{"signs": "+" * robot.n, "cases": 1, "failures": 1}],
        "checks": [
            {
                "check": bad,
                "cases": 1,
                "failures": 1,
                **dict.fromkeys(
                    (
                        "max_translation_error",
                        "median_translation_error",
                        "max_rotation_error",
                        "median_rotation_error",
                    )
                ),
            }
        ],
        "failing_cases": 1,
        "failures": [
            {
                "case": 0,
                "kind": bad,
                "signs": "+" * robot.n,
                "family": "",
                "pose": fk(robot, np.array(q)).tolist(),
                "q": q,
                "status": "ok",
                "message": bad,
                "problems": [bad],
                "returned": 1,
                "solutions": [[None] * 6],
                "translation_errors": [None],
                "rotation_errors": [None],
                "wrong": [True],
                "missing": [{"config": bad, "q": q}],
            }
        ],
        "notes": [{"case": 0, "kind": bad, "what": bad, "hint": bad}],
        "tested_output": {"stdout": {"bytes": 5, "head": bad}, "stderr": {"bytes": 0, "head": ""}},
    }


def test_untrusted_text_is_escaped_and_notes_and_nan_solutions_render():
    robot = load_robot("puma560")
    text = verify_page(_hostile_report(), robot, command="ikcheck verify '<x>'")
    page = Page(text)
    assert not page.find("script")
    assert '<script>alert("x")</script>' not in text
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;&amp;amp;" in text
    assert len(page.find("tr", class_="note-row")) == 1
    assert page.find("a", href="#case-0")  # the note links to its case
    assert "not finite" in text  # the NaN solution is an empty drawing, not a crash
    assert "error distributions" in text.lower() and "not in this report" in text


def test_page_names_are_safe_unique_and_never_index():
    names = ["alice", "Alice", "bob", "a b", "a_b", "../../etc", "index", "x" * 300, "é", '<b>"']
    files = page_names(names)
    assert len(set(files.values())) == len(names)
    assert len({f.lower() for f in files.values()}) == len(names)
    for f in files.values():
        assert re.fullmatch(r"sub-[A-Za-z0-9_-]+\.html", f) and len(f) < 100
    assert INDEX not in files.values()
    assert files["bob"] == "sub-bob.html"


GRADED = {
    "good.py": (ROOT / "samples" / "puma560_ik.py").read_text(encoding="utf-8"),
    'we<i>rd "name" & co.py': (ROOT / "samples" / "buggy_unreachable.py").read_text(
        encoding="utf-8"
    ),
    "broken.py": "def ik(T:\n",
}


def test_grade_html_class_page_links_every_submission_page(invoke, tmp_path):
    folder = tmp_path / "subs"
    folder.mkdir()
    for name, code in GRADED.items():
        (folder / name).write_text(code, encoding="utf-8")
    out = tmp_path / "site"
    result = invoke(
        "grade",
        "puma560",
        str(folder),
        "--samples",
        "1",
        "--no-cache",
        "--html",
        str(out),
        "--json",
        str(tmp_path / "grade.json"),
    )
    assert result.exit_code == 1, result.output
    objects = json.loads((tmp_path / "grade.json").read_text(encoding="utf-8"))
    index = Page((out / INDEX).read_text(encoding="utf-8"))
    rows = index.find("tr", class_="submission")
    assert [r[1]["data-submission"] for r in rows] == [o["submission"] for o in objects]
    assert len(index.find("script")) == 1  # the sorting, inline
    assert len(index.find("svg", class_="chart")) == 1  # the score histogram
    assert sum(int(b[1]["data-count"]) for b in index.find("rect", class_="bar")) == 3
    links = [a[1]["href"] for a in index.find("a") if not a[1]["href"].startswith("#")]
    assert len(links) == len(objects)
    for href, obj in zip(links, objects):
        target = out / href
        assert target.is_file() and target.parent == out
        sub = Page(target.read_text(encoding="utf-8"))
        assert sub.find("a", href=INDEX)
        assert sub.find("h1")[0][2] == f"ikcheck grade: {obj['submission']}"
        assert sub.find(id="score")[0][2] == f"{obj['score']:.2f}"
        verdict = sub.find(id="verdict")[0][2]
        if "error" in obj:
            assert verdict == "ERROR" and sub.find("pre", id="error")
        else:
            assert verdict == ("PASSED" if obj["passed"] else "FAILED")
            assert len(sub.find("g", class_="cell")) == 64
            for key, value in obj["totals"].items():
                assert str(value) in sub.find("div", data_counter=key)[0][2]
        (command,) = sub.find("pre", id="command-line")
        assert command[2].startswith("ikcheck verify puma560 --ik ")
    for row, obj in zip(rows, objects):
        assert obj["reason"] in row[2] and f"{obj['score']:.2f}" in row[2]
    # The same objects give the same pages.
    again = grade_pages(objects, load_robot("puma560"), command="c", commands={})
    assert again == grade_pages(objects, load_robot("puma560"), command="c", commands={})


def test_stick_figure_follows_the_fk_frames():
    robot = load_robot("puma560")
    q = np.array([0.3, -0.4, 0.5, 0.6, -0.7, 0.8])
    s = stick(robot, q)
    frames = fk_frames(robot, q[None])[0]
    np.testing.assert_allclose(s.links[-1], fk(robot, q)[:3, 3], atol=1e-12)
    np.testing.assert_allclose(s.links[0], np.zeros(3))
    for o in frames[:, :3, 3]:  # every joint origin is a corner of the polyline
        assert np.min(np.linalg.norm(s.links - o, axis=1)) < 1e-12
    view = view_of(robot, [s])
    assert np.all(np.abs(s.links - view.centre) <= view.half)


# ---------------------------------------------------------------- plots


def test_plot_without_matplotlib_says_what_to_install(invoke, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    result = invoke("solve", "puma560", *POSE, "--plot", str(tmp_path / "x.png"))
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        "Error: plots need matplotlib: pip install 'ikcheck[plots]'"
    ]
    assert not (tmp_path / "x.png").exists()


def test_plot_refuses_other_extensions(invoke, tmp_path):
    result = invoke(
        "fk", "puma560", "0", "0", "0", "0", "0", "0", "--plot", str(tmp_path / "x.pdf")
    )
    assert result.exit_code == 2 and "ending in .png or .svg" in result.stderr


def test_solve_plot_one_panel_per_configuration_same_bytes(invoke, tmp_path):
    pytest.importorskip("matplotlib")
    paths = [tmp_path / "a.svg", tmp_path / "b.svg"]
    for path in paths:
        result = invoke("solve", "puma560", *POSE, "--plot", str(path), "--json", "-")
        assert result.exit_code == 0, result.output
    solutions = json.loads(result.stdout)[0]["solutions"]
    text = paths[0].read_text(encoding="utf-8")
    assert paths[0].read_bytes() == paths[1].read_bytes()
    assert len(re.findall(r'<g id="axes_\d+"', text)) == len(solutions) == 8
    assert "<dc:date>" not in text
    png = tmp_path / "c.png"
    result = invoke("fk", "puma560", "10", "20", "30", "40", "50", "60", "--plot", str(png))
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_notes_section_lists_every_note_of_the_report(invoke, tmp_path):
    unclamped = str(ROOT / "tests" / "independent_iks" / "puma_unclamped.py")
    html, js = tmp_path / "n.html", tmp_path / "n.json"
    result = invoke("verify", "puma560", "--ik", unclamped, "--html", str(html), "--json", str(js))
    assert result.exit_code == 0, result.output
    report = json.loads(js.read_text(encoding="utf-8"))
    page = Page(html.read_text(encoding="utf-8"))
    assert report["notes"], "the unclamped IK has cases decided by rounding"
    rows = page.find("tr", class_="note-row")
    assert len(rows) == len(report["notes"])
    for row, note in zip(rows, report["notes"]):
        assert str(note["case"]) in row[2] and note["what"] in row[2] and note["hint"] in row[2]
    assert page.find("div", data_counter="notes")[0][2].endswith(str(report["totals"]["notes"]))


# ------------------------------------------------------------------ compare --html


def _chromium() -> str | None:
    import shutil

    return next(
        (p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p),
        None,
    )


@pytest.fixture(scope="module")
def compare_run(tmp_path_factory):
    """compare --html and --json of a correct IK, a long-labelled --ik-cmd (a wide table),
    a buggy one and one that cannot load: (rows of the JSON, page text, folder)."""
    from click.testing import CliRunner

    from ikcheck.cli import main

    folder = tmp_path_factory.mktemp("compare_html")
    cmd = f"{sys.executable} {ROOT / 'samples' / 'puma560_ik_cmd.py'}"
    args = ["compare", "puma560", "--ik", GOOD, "--ik", BUGGY, "--ik", str(folder / "none.py")]
    args += ["--ik-cmd", cmd, "--samples", "1", "--json", str(folder / "c.json")]
    result = CliRunner().invoke(main, [*args, "--html", str(folder / "c.html")])
    assert result.exit_code in (0, 1), result.output
    rows = json.loads((folder / "c.json").read_text(encoding="utf-8"))["results"]
    return rows, (folder / "c.html").read_text(encoding="utf-8"), folder


def test_compare_page_gives_each_ik_its_verdict_as_the_table_does(compare_run):
    rows, text, _ = compare_run
    assert [(r["passed"], bool(r["error"])) for r in rows] == [
        (True, False),
        (False, False),
        (False, True),
        (True, False),
    ]  # the --ik-cmd row comes after the --ik ones
    page = Page(text)
    badges = page.find("p", class_="verdict")
    assert [b[2] for b in badges] == [
        "ERROR" if r["error"] else "PASSED" if r["passed"] else "FAILED" for r in rows
    ]
    assert not page.find(id="verdict")  # one badge per row, no page-wide id
    (box,) = page.find("div", id="results")
    assert "scroll" in box[1]["class"] and rows[3]["label"] in box[2]


@pytest.mark.skipif(_chromium() is None, reason="no Chromium (apt-get install -y chromium)")
def test_compare_page_in_a_browser_colours_each_verdict_and_scrolls_a_wide_table(compare_run):
    """Headless Chromium, a window narrower than the table: the screenshot shows the
    PASSED, FAILED and ERROR badges in their colours (each as many pixels as a badge has),
    and the table's box scrolls sideways within the page instead of cutting it off."""
    import subprocess

    Image = pytest.importorskip("PIL.Image")
    _, text, folder = compare_run
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-background-networking", "--disable-component-update",
             "--hide-scrollbars", f"--user-data-dir={folder / 'profile'}",
             "--window-size=760,900"]  # fmt: skip
    shot = folder / "compare.png"
    page = folder / "c.html"
    command = [_chromium(), *flags, f"--screenshot={shot}", page.as_uri()]
    subprocess.run(command, check=True, capture_output=True, timeout=120)
    with Image.open(shot) as im:
        colours = im.convert("RGB").getcolors(maxcolors=1 << 20)
    count = {rgb: n for n, rgb in colours}
    badge = 60 * 20  # a badge is about 110 x 32 px
    assert count.get((0x2E, 0x7D, 0x32), 0) > 2 * badge  # two PASSED
    assert count.get((0xC6, 0x28, 0x28), 0) > badge  # one FAILED
    assert count.get((0x6D, 0x4C, 0x41), 0) > badge  # one ERROR
    # the geometry, measured by the browser itself on a copy of the page
    probe = (
        "<script>const d=document.getElementById('results');"
        "document.body.dataset.geometry=[d.scrollWidth,d.clientWidth,"
        "Math.round(d.getBoundingClientRect().right),innerWidth,"
        "getComputedStyle(d).overflowX].join(' ');</script></body>"
    )
    probed = folder / "probe.html"
    probed.write_text(text.replace("</body>", probe, 1), encoding="utf-8")
    dump = [_chromium(), *flags, "--dump-dom", probed.as_uri()]
    dom = subprocess.run(dump, check=True, capture_output=True, timeout=120, text=True).stdout
    geometry = re.search(r'data-geometry="([^"]*)"', dom).group(1)
    scroll, client, right, viewport, overflow = geometry.split()
    assert int(scroll) > int(client)  # the table is wider than its box ...
    assert int(right) <= int(viewport) and overflow == "auto"  # ... which scrolls in the page
