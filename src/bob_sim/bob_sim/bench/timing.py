"""Summaries of measured times (latencies, step periods), shared by nodes and benchmarks."""
from __future__ import annotations

import numpy as np


def summary(values_ms) -> dict:
    """count, mean, p50, p90, p99 and max of times in milliseconds."""
    v = np.asarray(values_ms, dtype=float)
    if v.size == 0:
        return {"count": 0}
    p50, p90, p99 = np.percentile(v, [50, 90, 99])
    return {"count": int(v.size), "mean": float(v.mean()), "p50": float(p50), "p90": float(p90),
            "p99": float(p99), "max": float(v.max())}
