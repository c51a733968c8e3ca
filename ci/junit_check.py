"""Read a ripples JUnit file with a real JUnit consumer (junitparser) and
hold it against the JSON document of the same run.

Usage: python ci/junit_check.py FILE.xml FILE.json

Checks: the counts a dashboard shows (tests, failures, errors, skipped)
equal the JSON's; a finding is skipped with a message starting with
"finding:"; every case name is ASCII and unique within its class.
Prints one line and exits 0, or names every mismatch and exits 1.
"""
import json
import sys

from junitparser import Error, Failure, JUnitXml, Skipped


def main(xml_path, json_path):
    doc = json.load(open(json_path, encoding="utf-8"))
    xml = JUnitXml.fromfile(xml_path)
    suites = [xml] if xml._tag == "testsuite" else list(xml)
    cases = [c for s in suites for c in s]
    problems = []
    seen = set()
    kinds = {"pass": 0, "failure": 0, "error": 0, "skipped": 0}
    for c in cases:
        key = (c.classname, c.name)
        if key in seen:
            problems.append(f"name repeated in its class: {key}")
        seen.add(key)
        if not c.name.isascii():
            problems.append(f"name not ASCII: {c.name!r}")
        results = c.result
        if not results:
            kinds["pass"] += 1
        for r in results:
            if isinstance(r, Failure):
                kinds["failure"] += 1
            elif isinstance(r, Error):
                kinds["error"] += 1
            elif isinstance(r, Skipped):
                kinds["skipped"] += 1
    for s in suites:
        stated = (s.tests, s.failures, s.errors, s.skipped)
        counted = (len(list(s)), kinds["failure"], kinds["error"], kinds["skipped"])
        if stated != counted:
            problems.append(f"suite {s.name}: attributes say {stated}, its cases are {counted}")
    if doc["kind"] == "ripples-verify":
        rows = doc["rows"]
        want = {
            "pass": sum(r["verdict"] == "pass" for r in rows),
            "failure": sum(r["verdict"] == "fail" for r in rows),
            "error": sum(r["verdict"] == "undetermined" for r in rows),
            "skipped": sum(r["verdict"] == "finding" for r in rows),
        }
        for c in cases:
            for r in c.result:
                if isinstance(r, Skipped) and not (r.message or "").startswith("finding: "):
                    problems.append(f"{c.name}: skipped without 'finding: ': {r.message!r}")
    elif doc["kind"] == "ripples-conform":
        results = doc["cases"]
        want = {
            "pass": sum(c["verdict"] == "pass" for c in results),
            "failure": sum(c["verdict"] != "pass" for c in results),
            "error": 0,
            "skipped": len(doc["not_run"]),
        }
    else:
        problems.append(f"unknown document kind {doc['kind']!r}")
        want = kinds
    if kinds != want:
        problems.append(f"the JUnit file has {kinds}, the JSON {want}")
    if problems:
        for p in problems:
            print(f"junit: {p}", file=sys.stderr)
        return 1
    print(
        f"junit: {len(cases)} test cases read by junitparser: {kinds['pass']} passed, "
        f"{kinds['failure']} failed, {kinds['error']} errors, {kinds['skipped']} skipped; "
        "names ASCII and unique; counts equal the JSON's"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
