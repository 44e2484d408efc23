"""Golden regression: three short reference runs against their committed summaries
(golden/CASE.json, written by scripts/regenerate_golden.py), a tolerance per quantity.

How each tolerance is derived. The engine is deterministic (the same input gives the same
output bit for bit), so a run's spread cannot be measured by repeating it; it is measured
by perturbing the run a little. The script runs each case again under four tiny changes
(golden_cases.py): the drives with the preload moved by +-0.01 N and the IDA relative
tolerance by +-10 %, the strip with the frequency moved by +-0.01 Hz and its motion's
phase by +-0.1 rad; it records per quantity its sensitivity, the largest change any of
them made, and which one. A change that leaves the model alone (a reordered sum, a solver
setting) moves a quantity by about as much as these do, so the tolerance is

    tolerance = SENSITIVITY_FACTOR x sensitivity + RELATIVE_FLOOR x |value|

the factor 3 a margin over the four samples, the floor for the quantities no perturbation
moves (the driver's speed, the analysis frequencies): round-off is far below it (the
boundary elements on one thread against two: 7e-15 dB; the drives bit-identical).
Element counts must match exactly. As measured when the files were written: sound
power 0.16 dB on the two-pulley drive and 0.06 dB on paper-layout-1 (tolerances 0.5 and
0.2 dB; the short windows leave the contact events sensitive to the slightest change),
the static tensions 0.01 N (they follow the preload; the time march leaves them alone),
the mean span tensions 0.07 to 0.5 N, the strip's levels 7e-5 to 4e-4 dB (no time march;
the phase moves them by round-off only).
"""

from __future__ import annotations

import json

import pytest
from golden_cases import CASES, GOLDEN_DIR

SENSITIVITY_FACTOR = 3.0
RELATIVE_FLOOR = 1e-9


def tolerance(quantity: dict) -> float:
    """A pinned quantity's tolerance from its committed value and sensitivity."""
    return SENSITIVITY_FACTOR * quantity["sensitivity"] + RELATIVE_FLOOR * abs(quantity["value"])


@pytest.mark.parametrize("name", CASES)
def test_run_matches_its_golden_summary(name):
    golden = json.loads((GOLDEN_DIR / f"{name}.json").read_text(encoding="utf-8"))
    run, _ = CASES[name]
    got = run()
    assert sorted(got) == sorted(golden["quantities"]), "regenerate: the pinned set changed"
    off = []
    for key, quantity in golden["quantities"].items():
        if isinstance(quantity["value"], int):
            ok = got[key] == quantity["value"]
        else:
            ok = abs(got[key] - quantity["value"]) <= tolerance(quantity)
        if not ok:
            off.append(
                f"{key}: {got[key]!r}, golden {quantity['value']!r} +- {tolerance(quantity):.3g}"
            )
    assert not off, (
        f"{name} moved from its golden summary (an intended model change: run "
        "scripts/regenerate_golden.py and record it in CHANGELOG.md):\n" + "\n".join(off)
    )


def test_sensitivities_were_measured_under_the_cases_perturbations():
    # Perturbations edited in golden_cases.py without regenerating leave stale tolerances.
    for name, (_, perturbations) in CASES.items():
        golden = json.loads((GOLDEN_DIR / f"{name}.json").read_text(encoding="utf-8"))
        assert golden["perturbations"] == list(perturbations), name
