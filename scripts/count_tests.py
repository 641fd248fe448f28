#!/usr/bin/env python3
"""Counts gtest/rostest cases in catkin's JUnit XML results and prints 'N passed, N failed'.

Exits 1 when a case failed or errored, when a result file is unreadable, or when there are no
results at all (a test binary that crashed before writing XML counts as a failure: catkin then
writes a result with a failure element for it).
"""
import pathlib
import sys
import xml.etree.ElementTree as ET


def main(root: str) -> int:
    passed, failed, broken = 0, 0, []
    files = sorted(pathlib.Path(root).rglob("*.xml"))
    for f in files:
        try:
            tree = ET.parse(f)
        except ET.ParseError as e:
            broken.append(f"{f}: {e}")
            continue
        for case in tree.getroot().iter("testcase"):
            if case.find("skipped") is not None:
                continue
            if case.find("failure") is not None or case.find("error") is not None:
                failed += 1
                print(f"FAILED: {f.parent.name}/{f.name}: {case.get('classname')}.{case.get('name')}")
            else:
                passed += 1
    for b in broken:
        print(f"UNREADABLE RESULT: {b}")
    if not files:
        print("no test results found")
    print(f"{passed} passed, {failed + len(broken)} failed")
    return 0 if files and failed == 0 and not broken else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "build/test_results"))
