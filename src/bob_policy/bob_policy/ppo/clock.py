"""Where a training iteration's time goes: seconds per named phase, summed over a run.

`with clock("act"): ...` adds the block's wall-clock time to the phase "act". Torch
runs CPU operations synchronously, so a phase's time is its own (no hidden queue).
The trainer times acting, the environment (physics apart from the rest of its step),
the rollout storage, GAE, the PPO update (forward, backward, optimizer), the
normaliser and logging; `./bob bench train` prints the split and writes it as JSON.
"""
from __future__ import annotations

import time
from contextlib import contextmanager


class PhaseClock:
    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._mark = time.perf_counter()

    def add(self, phase: str, seconds: float) -> None:
        self.seconds[phase] = self.seconds.get(phase, 0.0) + seconds

    @contextmanager
    def __call__(self, phase: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            self.add(phase, time.perf_counter() - start)

    def mark(self) -> None:
        """Start a stopwatch for `lap`."""
        self._mark = time.perf_counter()

    def lap(self, phase: str) -> None:
        """Add the time since the last mark or lap to `phase` (for phases that follow
        each other in a loop, where nested blocks would hide the code)."""
        now = time.perf_counter()
        self.add(phase, now - self._mark)
        self._mark = now

    def reset(self) -> None:
        self.seconds.clear()

    def split(self, samples: int, wall_s: float) -> dict:
        """Per phase: seconds, microseconds per sample and share of the wall-clock
        (what no phase covers is reported as "other")."""
        out = {}
        covered = 0.0
        for phase, s in sorted(self.seconds.items(), key=lambda kv: -kv[1]):
            out[phase] = {"s": s, "us_per_sample": 1e6 * s / max(samples, 1), "share": s / max(wall_s, 1e-12)}
            covered += s
        rest = max(wall_s - covered, 0.0)
        out["other"] = {"s": rest, "us_per_sample": 1e6 * rest / max(samples, 1), "share": rest / max(wall_s, 1e-12)}
        return out
