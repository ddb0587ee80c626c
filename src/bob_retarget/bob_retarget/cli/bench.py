"""`./bob bench retarget`: retargeting speed on a long take, IK refinement on.

Times the whole pipeline (read, clean, transfer, contacts, IK, clip with MuJoCo
FK, quality report) on the 2,752-frame CMU hop take, best of --repeat runs,
and reports capture frames retargeted per second (the issue's measure; the
clip itself has a quarter as many frames at 30 fps), the per-stage times, and
the same with the IK off. Writes results/bench_retarget.json.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

from bob_description.results import write_results

TARGET_FPS = 500.0


def _run(path: Path, options: dict, repeat: int) -> dict:
    from ..pipeline.retarget import retarget_bvh
    best, result = None, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = retarget_bvh(path, options=options)
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    frames = result.clip.provenance["source_frames"]
    return {"seconds": round(best, 3), "source_frames": frames, "clip_frames": result.clip.num_frames,
            "source_frames_per_s": round(frames / best, 1), "clip_frames_per_s": round(result.clip.num_frames / best, 1),
            "stages_s": result.timings, "quality": result.report["summary"]}


def main(argv: list[str] | None = None) -> int:
    from ..data import bvh_path
    from ..pipeline.retarget import load_options
    parser = argparse.ArgumentParser(prog="bob bench retarget", description=__doc__)
    parser.add_argument("--file", type=Path, default=None, help="BVH file (default: the shipped CMU 01_01 hop take)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("results") / "bench_retarget.json")
    args = parser.parse_args(argv)
    path = args.file or bvh_path("cmu_hop_turnaround_01_01")
    results = {"machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                           "python": platform.python_version()},
               "file": path.name, "target_source_frames_per_s": TARGET_FPS}
    results["ik_on"] = _run(path, load_options(), args.repeat)
    results["ik_off"] = _run(path, load_options(overrides={"ik.enabled": False}), max(1, args.repeat - 1))
    on = results["ik_on"]
    print(f"retarget {path.name}: {on['source_frames']} capture frames -> {on['clip_frames']} clip frames "
          f"in {on['seconds']:.2f} s (best of {args.repeat})")
    print(f"  IK on : {on['source_frames_per_s']:8.0f} capture frames/s  ({on['clip_frames_per_s']:.0f} clip frames/s)"
          f"  target >= {TARGET_FPS:.0f}: {'met' if on['source_frames_per_s'] >= TARGET_FPS else 'NOT met'}")
    print(f"  IK off: {results['ik_off']['source_frames_per_s']:8.0f} capture frames/s")
    print(f"  stages (s): {on['stages_s']}")
    write_results(args.out, results, tag=" ")
    return 0


if __name__ == "__main__":
    sys.exit(main())
