"""Engine speed and memory: wall seconds per simulated second of the tooth-chain model,
beside the Exudyn peer of ../shared/peers/ on the peer's own problem.

Cases, each run in its own process over the same simulated window (after no settling):
- the peer's problem: a 217-tooth belt on a 22-tooth crank at 2000 r/min and a 48-tooth
  cam loaded with 10 N m, 300 N static (the headline, paired with the peer);
- paper-layout-3 (217 teeth, four pulleys);
- the peer's drive with 434 and 868 teeth: the cost against the belt's length on one
  layout (the cam moved out for the longer belts).

With --peer, the peer runs after each repeat of the headline case, with its friction
softened to 0.1 m/s (its usual setting) and, unless --no-equal-friction, at 1e-3 m/s
(nearer the elastic stick of beltcore's friction), each over the same window; the ratios
are medians of the paired runs' ratios. Peak memory is the engine's: the simulation's
rise of the process's peak resident set over its size before it (the Python imports
excluded). --set KEY=VALUE (repeatable, a TOML value) sets a configuration key in every
beltcore case, to benchmark an option.

    .venv/bin/python benchmarks/bench_engine.py [--window-s 0.06] [--repeat 3] \\
        [--peer /tmp/exu/bin/python] [--set contact.damping_ramp_mm=0.01] [--write-doc]

--write-doc also times `beltcore run paper-layout-3 --no-report` end to end (the median of
--repeat runs) and `beltcore validate --jobs 2` (once), and writes docs/performance.md
with the date, the machine and the commit (about 10 minutes with the peer).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import tomllib

REPO = Path(__file__).resolve().parents[1]
PEER = REPO.parent / "shared" / "peers" / "exudyn_chain_bench.py"


def peer_drive(teeth: int) -> str:
    """The peer's problem for a belt of `teeth`: 22/48 at 2000 r/min, 10 N m, 300 N."""
    pitch = 9.525
    center = (teeth * pitch - math.pi * 70 * pitch / (2 * math.pi)) / 2  # a string's
    return f"""
[belt]
teeth = {teeth}
pitch_mm = {pitch}
[[pulley]]
name = "crank"
teeth = 22
center_mm = [0.0, 0.0]
drive = {{ speed_rpm = 2000.0 }}
[[pulley]]
name = "cam"
teeth = 48
center_mm = [0.0, {center:.3f}]
slide_direction = [0.0, 1.0]
slide_travel_mm = 20.0
load = {{ torque_nm = 10.0 }}
[preload]
tension_n = 300.0
adjust = "cam"
"""


HEADLINE = "peer's problem (217 teeth, 22/48)"
CASES = {
    HEADLINE: peer_drive(217),
    "paper-layout-3 (217 teeth)": "paper-layout-3",
    "peer's drive, 434 teeth": peer_drive(434),
    "peer's drive, 868 teeth": peer_drive(868),
}


def resident_mb() -> float:
    """The process's resident set now, MB."""
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * resource.getpagesize() / 2**20


def run_case(source: str, window_s: float, sets: list[str]) -> dict:
    """Child process: simulate `window_s` of the drive, report speed and peak memory."""
    import beltcore
    from beltcore.cases import apply_values
    from beltcore.config import validate_config
    from beltcore.simulation import simulate

    if "\n" in source:
        config = beltcore.parse_config(source, "<benchmark>")
    else:
        config = beltcore.load_config(source)
    data = apply_values(
        config.model_dump(exclude_none=True),
        {
            key: tomllib.loads(f"v = {value}")["v"]
            for key, _, value in (s.partition("=") for s in sets)
        },
    )
    speed = next(p["drive"]["speed_rpm"] for p in data["pulley"] if "drive" in p)
    revolution = 60.0 / speed
    data.setdefault("simulation", {})
    data["simulation"].update(
        {
            "settle_revolutions": 0.0,
            "record_revolutions": window_s / revolution,
            "sample_rate_hz": 20000.0,
        }
    )
    config = validate_config(data)
    before = resident_mb()
    start = time.perf_counter()
    result = simulate(config)
    simulate_s = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    solver = result.solver
    simulated = float(result.time_s[-1])
    return {
        "teeth": int(result.tooth_state.shape[1]),
        "simulated_s": simulated,
        "wall_s": solver["wall_s"],
        "simulate_s": simulate_s,
        "wall_per_simulated_s": solver["wall_s"] / simulated,
        "steps": solver["steps"],
        "events": solver["events"],
        "reinitialisations": solver["reinitialisations"],
        "jacobian_evaluations": solver["jacobian_evaluations"],
        "engine_peak_mb": peak - before,
        "process_peak_mb": peak,
    }


def child(source: str, window_s: float, sets: list[str]) -> dict:
    """run_case in a process of its own (this script with --child): its report."""
    command = [sys.executable, __file__, "--child", source, "--window-s", str(window_s)]
    for item in sets:
        command += ["--set", item]
    out = subprocess.run(command, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--window-s", type=float, default=0.06, help="simulated window, s")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case (median)")
    parser.add_argument("--peer", help="python with exudyn installed, to run the peer too")
    parser.add_argument(
        "--no-equal-friction", action="store_true", help="skip the peer at 1e-3 m/s"
    )
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--cases", help="comma-separated case numbers (1-4) to run")
    parser.add_argument(
        "--write-doc", action="store_true", help="also time the CLI and write docs/performance.md"
    )
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(run_case(args.child, args.window_s, args.set)))
        return 0

    def run_peer(vreg: float) -> dict:
        peer_args = ["--solver", "GA", "--h", "2e-5", "--tend", str(args.window_s)]
        out = subprocess.run(
            [args.peer, str(PEER), *peer_args, "--vreg", str(vreg)],
            capture_output=True,
            text=True,
            check=True,
        )
        return json.loads(out.stdout.strip().splitlines()[-1])

    # The peer runs right after each repeat of the headline case, so that each ratio
    # pairs runs made in the same state of a machine whose speed drifts.
    with_peer = bool(args.peer) and PEER.exists()
    frictions = [0.1] if args.no_equal_friction else [0.1, 1e-3]
    chosen = list(CASES.items())
    if args.cases:
        chosen = [chosen[int(k) - 1] for k in args.cases.split(",")]
    rows = []
    peers: dict[float, list[dict]] = {v: [] for v in frictions}
    ratios: dict[float, list[float]] = {v: [] for v in frictions}
    for name, source in chosen:
        runs = []
        for _ in range(args.repeat):
            runs.append(child(source, args.window_s, args.set))
            if with_peer and name == HEADLINE:
                for vreg in frictions:
                    peer = run_peer(vreg)
                    peers[vreg].append(peer)
                    ratios[vreg].append(runs[-1]["wall_per_simulated_s"] / peer["wall_per_sim_s"])
                    print(json.dumps({"peer_vreg_m_per_s": vreg, **peer}))
        median = statistics.median(r["wall_per_simulated_s"] for r in runs)
        row = dict(runs[0], case=name, wall_per_simulated_s=median, repeats=len(runs))
        row["engine_peak_mb"] = max(r["engine_peak_mb"] for r in runs)
        print(json.dumps(row))
        rows.append(row)
    settings = ", ".join(args.set) if args.set else "the defaults"
    lines = [
        f"beltcore ({settings}), {args.window_s * 1e3:.0f} ms windows, medians of {args.repeat}:",
        "",
        "| case | teeth | wall per simulated s | steps | events | restarts | engine peak memory |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['teeth']} | {r['wall_per_simulated_s']:.1f} s | {r['steps']} | "
            f"{r['events']} | {r['reinitialisations']} | {r['engine_peak_mb']:.0f} MB |"
        )
    lines.append("")
    by_teeth = {r["teeth"]: r["wall_per_simulated_s"] for r in rows if "peer's" in r["case"]}
    if len(by_teeth) > 1 and 217 in by_teeth:
        costs = " : ".join(f"{by_teeth[t] / by_teeth[217]:.2f}" for t in sorted(by_teeth))
        lines += [
            f"Cost against belt length on the peer's drive ({sorted(by_teeth)} teeth): {costs}.",
            "",
        ]
    for vreg in frictions:
        if not ratios[vreg]:
            continue
        peer_median = statistics.median(p["wall_per_sim_s"] for p in peers[vreg])
        r = ratios[vreg]
        lines += [
            f"Peer (Exudyn generalized-alpha, friction regularised over {vreg:g} m/s): "
            f"{peer_median:.0f} s per simulated s (median of {len(r)}); beltcore / peer = "
            f"{statistics.median(r):.4f} (pairs {min(r):.4f} to {max(r):.4f}).",
            "",
        ]
    print("\n" + "\n".join(lines))
    if args.write_doc:
        write_doc(args, lines, with_peer)
    return 0


def timed(command: list[str], cwd: Path) -> float:
    """Wall seconds of one run of `command` (its output thrown away)."""
    start = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, capture_output=True)
    return time.perf_counter() - start


def write_doc(args: argparse.Namespace, engine_lines: list[str], with_peer: bool) -> None:
    """Times the command line end to end and writes docs/performance.md."""
    sys.path.insert(0, str(REPO / "scripts"))
    from doc_tables import commit_hash, generated_by, write_page

    beltcore = str(Path(sys.executable).with_name("beltcore"))
    commit = commit_hash(REPO)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        run = [beltcore, "run", "paper-layout-3", "--no-report", "-o", str(work / "run")]
        runs = [timed(run, work) for _ in range(args.repeat)]
        validate = timed([beltcore, "validate", "--jobs", "2", "--quiet", "-o", "val"], work)
    peer = (
        f"with the Exudyn peer of `../shared/peers/{PEER.name}` run after each repeat of the "
        "headline case, over the same window"
        if with_peer
        else "without the peer"
    )
    lines = [
        "# Engine performance",
        "",
        f"{generated_by('bench_engine.py', 'benchmarks')} at commit {commit}, by "
        f"`benchmarks/bench_engine.py --window-s {args.window_s:g} --repeat {args.repeat} "
        f"--write-doc`, {peer}. Each case runs in its own process from its initial state, "
        "without settling; the ratios are medians of the paired runs' ratios.",
        "",
        *engine_lines,
        "## End to end",
        "",
        f"`beltcore run paper-layout-3 --no-report` (2 + 2 revolutions, its sound power "
        f"included): {statistics.median(runs):.2f} s wall, the median of {len(runs)} runs "
        f"({min(runs):.2f} to {max(runs):.2f}).",
        "",
        f"`beltcore validate --jobs 2` (the 18 cases and the width trend's section run, 2 + 2 "
        f"revolutions): {validate:.0f} s wall, one run.",
        "",
    ]
    write_page(REPO / "docs" / "performance.md", lines)
    print(f"wrote {REPO / 'docs' / 'performance.md'}")


if __name__ == "__main__":
    sys.exit(main())
