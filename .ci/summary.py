"""One closing line over the test suites' JUnit reports: ``total: N passed, N failed, N skipped``.

Exits 1 when a report records a failure or an error (make stops at a failing suite before this runs)."""

import sys
import xml.etree.ElementTree as ET

KEYS = ("tests", "failures", "errors", "skipped")


def counts(path: str) -> dict[str, int]:
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
    return {k: sum(int(s.get(k, 0)) for s in suites) for k in KEYS}


def main(paths: list[str]) -> int:
    if not paths:
        print("no JUnit reports given", file=sys.stderr)
        return 1
    total = dict.fromkeys(KEYS, 0)
    for path in paths:
        c = counts(path)
        print(f"{path}: {c['tests']} tests, {c['failures'] + c['errors']} failed, {c['skipped']} skipped")
        total = {k: total[k] + c[k] for k in KEYS}
    failed = total["failures"] + total["errors"]
    print(f"total: {total['tests'] - failed - total['skipped']} passed, {failed} failed, {total['skipped']} skipped")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
