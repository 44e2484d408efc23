"""The land-resolved belt's cost beside the paper's chain, on the engine benchmark's
problem (paper-layout-3), measured side by side in one run.

Each repeat runs the paper's chain and then the land-resolved belt at each resolution
asked for, one process each (`bench_engine.py --child`), over the same simulated window
from the initial state without settling. Reported per model, as medians over the
repeats: the time march's wall per simulated second (the engine benchmark's figure), the
whole `simulate` call (the static stage, the march and the sampling), integration steps,
contact events and the engine's peak memory; and each land resolution's ratios to the
paper's chain, medians of the ratios of the runs made in the same repeat.

    .venv/bin/python benchmarks/bench_land.py [--window-s 0.06] [--repeat 3]
        [--segments 8,16] [--write-doc]

--write-doc writes docs/land-cost-measured.md with the date, the machine and the commit
(about 3 minutes with the defaults).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from bench_engine import child

REPO = Path(__file__).resolve().parents[1]
PROBLEM = "paper-layout-3"
PAPER = "paper's chain"  # the model every ratio is taken against


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--window-s", type=float, default=0.06, help="simulated window, s")
    parser.add_argument("--repeat", type=int, default=3, help="side-by-side repeats (median)")
    parser.add_argument("--segments", default="8,16", help="land segments, comma-separated")
    parser.add_argument("--write-doc", action="store_true", help="write the measured page")
    args = parser.parse_args()
    models: dict[str, list[str]] = {PAPER: []}
    for m in (int(v) for v in args.segments.split(",")):
        models[f"land-resolved, {m} segments"] = ['belt.model="land"', f"belt.land_segments={m}"]
    runs: dict[str, list[dict]] = {name: [] for name in models}
    for _ in range(args.repeat):
        for name, sets in models.items():
            runs[name].append(child(PROBLEM, args.window_s, sets))
            print(json.dumps({"model": name, **runs[name][-1]}), flush=True)
    paper = runs[PAPER]

    def median(name: str, key: str) -> float:
        return statistics.median(r[key] for r in runs[name])

    def ratio(name: str, key: str) -> str:
        values = [r[key] / p[key] for r, p in zip(runs[name], paper, strict=True)]
        return f"{statistics.median(values):.2f} ({min(values):.2f}-{max(values):.2f})"

    rows = []
    for name in models:
        row = [
            name,
            f"{median(name, 'wall_per_simulated_s'):.1f} s",
            f"{median(name, 'simulate_s'):.2f} s",
            f"{median(name, 'steps'):.0f}",
            f"{median(name, 'events'):.0f}",
            f"{max(r['engine_peak_mb'] for r in runs[name]):.0f} MB",
        ]
        if name == PAPER:
            row += ["1", "1"]
        else:
            row += [ratio(name, "wall_per_simulated_s"), ratio(name, "simulate_s")]
        rows.append(row)
    sys.path.insert(0, str(REPO / "scripts"))
    from doc_tables import commit_hash, generated_by, table, write_page

    lines = [
        "# The land-resolved belt's cost: measured",
        "",
        f"{generated_by('bench_land.py', 'benchmarks')} at commit {commit_hash(REPO)}, by "
        f"`benchmarks/bench_land.py --window-s {args.window_s:g} --repeat {args.repeat} "
        f"--segments {args.segments} --write-doc`: {PROBLEM} over {args.window_s * 1e3:.0f} ms "
        "from its initial state without settling, each model in its own process, the models "
        "run side by side in each repeat. Medians over the repeats; the ratios to the paper's "
        "chain are medians (and ranges) of the ratios within each repeat. The march is the "
        "engine benchmark's figure ([performance.md](performance.md)); the whole run adds the "
        "static stage and the sampling. What the land resolution is: "
        "[land-model.md](land-model.md).",
        "",
        *table(
            [
                "model",
                "march wall per simulated s",
                "whole run",
                "steps",
                "events",
                "engine peak memory",
                "march / paper's",
                "whole run / paper's",
            ],
            rows,
        ),
        "",
    ]
    print("\n".join(lines))
    if args.write_doc:
        write_page(REPO / "docs" / "land-cost-measured.md", lines)
        print(f"wrote {REPO / 'docs' / 'land-cost-measured.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
