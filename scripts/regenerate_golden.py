#!/usr/bin/env python3
"""Writes the golden regression summaries, tests/python/golden/CASE.json, that
tests/python/test_golden.py compares each run with.

For each case (tests/python/golden_cases.py) it runs the reference and each of the case's
tiny perturbations, and records per pinned quantity its value and its sensitivity: the
largest change any perturbation made. The test's tolerance per quantity is derived from
that sensitivity (see test_golden.py).

Run it after an intended model change, review the changes it prints, and record the
change in CHANGELOG.md:

    .venv/bin/python scripts/regenerate_golden.py [CASE ...]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))

from golden_cases import CASES, GOLDEN_DIR


def measure(name: str) -> dict:
    """The case's reference quantities and their sensitivity to its perturbations."""
    run, perturbations = CASES[name]
    reference = run()
    change = dict.fromkeys(reference, 0.0)
    under = dict.fromkeys(reference)
    for perturbation in perturbations:
        for key, value in run(perturbation).items():
            if abs(value - reference[key]) > change[key]:
                change[key], under[key] = abs(value - reference[key]), perturbation
    return {
        "case": name,
        "written_by": "scripts/regenerate_golden.py",
        "perturbations": list(perturbations),
        "quantities": {
            key: {"value": value, "sensitivity": change[key], "largest_under": under[key]}
            for key, value in reference.items()
        },
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", help=f"of {', '.join(CASES)} (default: all)")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.cases) - set(CASES))
    if unknown:
        parser.error(f"unknown case {', '.join(unknown)}: the cases are {', '.join(CASES)}")
    GOLDEN_DIR.mkdir(exist_ok=True)
    for name in args.cases or CASES:
        path = GOLDEN_DIR / f"{name}.json"
        old = json.loads(path.read_text())["quantities"] if path.exists() else {}
        golden = measure(name)
        path.write_text(json.dumps(golden, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {path}")
        for key, q in golden["quantities"].items():
            before = old.get(key, {}).get("value")
            moved = "" if before is None else f"  (was {before:.10g})"
            under = f" ({q['largest_under']})" if q["largest_under"] else ""
            print(f"  {key}: {q['value']:.10g}, sensitivity {q['sensitivity']:.3g}{under}{moved}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
