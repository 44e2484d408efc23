"""Engine speed and memory: wall seconds per simulated second of the tooth-chain model.

Runs each case in its own process (so the peak memory is the case's), a short window
after no settling, and prints one JSON line per case and a table. With --peer, also runs
the peer benchmark of ../shared/peers/ (an Exudyn model of the same 217-tooth chain) in
the same session, once after each repeat of the 217-tooth case, and reports the median
of those paired ratios.

    .venv/bin/python benchmarks/bench_engine.py [--window-s 0.005] [--repeat 3] [--peer PYTHON]
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PEER = REPO.parent / "shared" / "peers" / "exudyn_chain_bench.py"

TWO_PULLEY_434 = """
[belt]
teeth = 434
pitch_mm = 9.525
[[pulley]]
name = "crank"
teeth = 22
center_mm = [0.0, 0.0]
drive = { speed_rpm = 2000.0 }
[[pulley]]
name = "cam"
teeth = 48
center_mm = [0.0, 1900.0]
slide_direction = [0.0, 1.0]
slide_travel_mm = 100.0
load = { torque_nm = 10.0 }
[preload]
tension_n = 350.0
adjust = "cam"
"""

CASES = {
    "paper-layout-1 (132 teeth)": "paper-layout-1",
    "paper-layout-3 (217 teeth)": "paper-layout-3",
    "two pulleys (434 teeth)": TWO_PULLEY_434,
}


def run_case(source: str, window_s: float) -> dict:
    """Child process: simulate `window_s` of the drive, report speed and peak memory."""
    import beltcore
    from beltcore.config import validate_config
    from beltcore.simulation import simulate

    if "\n" in source:
        config = beltcore.parse_config(source, "<benchmark>")
    else:
        config = beltcore.load_config(source)
    data = config.model_dump(exclude_none=True)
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
    result = simulate(validate_config(data))
    solver = result.solver
    simulated = float(result.time_s[-1])
    return {
        "teeth": int(result.tooth_state.shape[1]),
        "simulated_s": simulated,
        "wall_s": solver["wall_s"],
        "wall_per_simulated_s": solver["wall_s"] / simulated,
        "steps": solver["steps"],
        "events": solver["events"],
        "reinitialisations": solver["reinitialisations"],
        "jacobian_evaluations": solver["jacobian_evaluations"],
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--window-s", type=float, default=0.005, help="simulated window, s")
    parser.add_argument("--repeat", type=int, default=1, help="runs per case (median)")
    parser.add_argument("--peer", help="python with exudyn installed, to run the peer too")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(run_case(args.child, args.window_s)))
        return 0

    def run_peer() -> dict:
        peer_args = ["--solver", "GA", "--h", "2e-5", "--tend", "0.06", "--vreg", "0.1"]
        out = subprocess.run(
            [args.peer, str(PEER), *peer_args], capture_output=True, text=True, check=True
        )
        return json.loads(out.stdout.strip().splitlines()[-1])

    # The peer runs right after each repeat of the 217-tooth case, so that each ratio
    # pairs two runs made in the same state of a machine whose speed drifts.
    with_peer = bool(args.peer) and PEER.exists()
    rows, peers, ratios = [], [], []
    for name, source in CASES.items():
        runs = []
        for _ in range(args.repeat):
            out = subprocess.run(
                [sys.executable, __file__, "--child", source, "--window-s", str(args.window_s)],
                capture_output=True,
                text=True,
                check=True,
            )
            runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
            if with_peer and source == "paper-layout-3":
                peers.append(run_peer())
                print(json.dumps({"peer": peers[-1]}))
                ratios.append(runs[-1]["wall_per_simulated_s"] / peers[-1]["wall_per_sim_s"])
        median = statistics.median(r["wall_per_simulated_s"] for r in runs)
        row = dict(runs[0], case=name, wall_per_simulated_s=median, repeats=len(runs))
        print(json.dumps(row))
        rows.append(row)
    print(
        textwrap.dedent("""
        | case | teeth | wall per simulated s | steps | events | restarts | peak memory |
        |---|---|---|---|---|---|---|""")
    )
    for r in rows:
        print(
            f"| {r['case']} | {r['teeth']} | {r['wall_per_simulated_s']:.0f} s | {r['steps']} | "
            f"{r['events']} | {r['reinitialisations']} | {r['peak_rss_mb']:.0f} MB |"
        )
    if ratios:
        peer_median = statistics.median(p["wall_per_sim_s"] for p in peers)
        print(
            f"\npeer (Exudyn GA, vreg 0.1 m/s): {peer_median:.0f} s per simulated s (median of "
            f"{len(peers)}); beltcore / peer = {statistics.median(ratios):.2f} (median of the "
            f"paired runs' ratios, {min(ratios):.2f} to {max(ratios):.2f})"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
