"""The quality gate: a retargeted clip's report decides whether it is written.

Each of the report's summary numbers below has a threshold in the options
(`config/retarget.yaml`, `gate`; `--set gate.KEY=VALUE`, null switches a check
off). A clip past any threshold is refused: the command exits non-zero with one
line naming each failing number and its limit, and nothing is written. An
explicit flag (`./bob retarget --write-poor`, the node's `write_poor`
parameter) writes it anyway, marked poor in its quality record
(`quality["gate"]["poor"]`); the retarget service still answers
`success=false` with the reason.

The thresholds let every shipped take through with room (docs/retargeting.md
has their numbers); a clip past them is one a policy should not learn from
(feet through the floor, limbs 10+ cm off the capture, bones turned 20+ deg off
the capture's, Euler flips left).
"""
from __future__ import annotations

from typing import Optional

# summary key -> (what it is, unit as printed)
METRICS = {
    "ee_error_mean_cm": ("end-effector error", "cm mean"),
    "ee_error_max_cm": ("end-effector error", "cm max"),
    "orientation_error_mean_deg": ("orientation error", "deg mean"),
    "euler_flips_left": ("Euler flips left", ""),
    "stance_float_max_cm": ("stance float", "cm max"),
    "penetration_cm": ("floor penetration", "cm"),
}


class QualityRefused(ValueError):
    """A clip the gate refused; str() is the one-line reason with the failing numbers."""


def verdict(summary: dict, thresholds: dict) -> dict:
    """{"passed", "poor", "failures": [{metric, value, limit, text}], "thresholds"} for a report summary."""
    unknown = sorted(set(thresholds) - set(METRICS))
    if unknown:
        raise ValueError(f"gate: unknown thresholds {unknown}; known: {sorted(METRICS)}")
    failures = []
    for key, limit in thresholds.items():
        if limit is None:
            continue
        value = summary[key]
        if value > float(limit):
            what, unit = METRICS[key]
            failures.append({"metric": key, "value": value, "limit": float(limit),
                             "text": f"{what} {value:g}{' ' + unit if unit else ''} > {float(limit):g} (gate.{key})"})
    return {"passed": not failures, "poor": False, "failures": failures,
            "thresholds": {k: v for k, v in thresholds.items()}}


def reason(gate: dict) -> str:
    """The failures as one line."""
    return "; ".join(f["text"] for f in gate["failures"])


def enforce(report: dict, write_poor: bool = False) -> Optional[str]:
    """Refuse (QualityRefused) a report the gate did not pass, or, with
    `write_poor`, mark it poor and return the reason; None when it passed."""
    gate = report.get("gate")
    if gate is None or gate["passed"]:          # (a DeepMimic import has no gate)
        return None
    if not write_poor:
        raise QualityRefused(f"REFUSED by the quality gate: {reason(gate)}; nothing written "
                             f"(--write-poor writes it anyway, marked poor)")
    gate["poor"] = True
    return reason(gate)
