"""``verify --junit FILE``: the checks of a verify report as JUnit XML.

GitHub Actions, GitLab and Jenkins show JUnit files as test results, so a student's own
CI can run ``ikcheck verify ... --junit report.xml`` and see each check pass or fail.
One ``<testcase>`` per row of verify's checks table; a failing one carries a ``<failure>``
whose message is the first failing case of that check (its kind, signs and problems).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

__all__ = ["junit_xml"]

#: Control characters other than tab, LF and CR are not allowed in XML 1.0 at all.
_XML_BAD = dict.fromkeys([*range(0, 9), 11, 12, *range(14, 32)], "?")


def _text(value) -> str:
    """``value`` as text that XML 1.0 can hold."""
    return str(value).translate(_XML_BAD)


def _first_failure(report: dict, check: str) -> dict | None:
    """The first listed failing case (``failures``) that fails ``check``."""
    for f in report.get("failures", []):
        if check in f.get("checks", ()):
            return f
    return None


def _case_words(f: dict) -> str:
    where = ", ".join(x for x in (f["kind"], f.get("signs", "")) if x)
    return f"case {f['case']} ({where}): " + "; ".join(f["problems"])


def _failure_message(report: dict, row: dict) -> str:
    head = f"{row['failures']} of {row['cases']} cases fail"
    f = _first_failure(report, row["check"])
    if f is None:
        return f"{head}; none among the first {len(report.get('failures', []))} failing cases"
    return f"{head}; first: {_case_words(f)}"


def _failure_details(f: dict | None) -> str:
    """The first failing case in full: pose, sampled q, what was returned."""
    if f is None:
        return "ikcheck verify --save-failures FILE writes every failing pose."
    lines = [_case_words(f), f"pose (m) = {f['pose']}"]
    if f.get("q") is not None:
        lines.append(f"sampled q (rad, m) = {f['q']}")
    lines.append(f"returned {f['returned']} row(s): {f['solutions']}")
    if f.get("missing"):
        lines.append("missing: " + ", ".join(m["config"] for m in f["missing"]))
    return "\n".join(lines)


def junit_xml(report: dict, name: str = "ikcheck verify") -> str:
    """The JUnit XML text of ``report`` (verify's report dict): ``testsuites`` holding one
    ``testsuite`` named ``name`` (robot added), one ``testcase`` per row of
    ``report["checks"]``."""
    rows = report["checks"]
    counts = {"tests": str(len(rows)), "failures": str(sum(r["failures"] > 0 for r in rows))}
    title = _text(f"{name}: {report['robot']}")
    root = ET.Element("testsuites", {"name": title, **counts})
    suite = ET.SubElement(root, "testsuite", {"name": title, **counts, "errors": "0"})
    props = ET.SubElement(suite, "properties")
    for key in ("robot", "seed", "solutions", "ikcheck_version"):
        if key in report:
            ET.SubElement(props, "property", {"name": key, "value": _text(report[key])})
    totals = report.get("totals", {})
    for row in rows:
        case = ET.SubElement(
            suite,
            "testcase",
            {"classname": _text(f"ikcheck.verify.{report['robot']}"), "name": row["check"]},
        )
        if row["failures"] > 0:
            failure = ET.SubElement(
                case, "failure", {"message": _text(_failure_message(report, row)), "type": "check"}
            )
            failure.text = _text(_failure_details(_first_failure(report, row["check"])))
        out = ET.SubElement(case, "system-out")
        out.text = _text(f"{row['cases']} cases, {row['failures']} failing")
    summary = ET.SubElement(suite, "system-out")
    summary.text = _text(
        ", ".join(f"{k} {v}" for k, v in totals.items()) + f"; passed: {report['passed']}"
    )
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"
