"""What ``eventswarm run`` prints: the summary of a run's metrics, its extensions and faults."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from eventswarm.cli.common import fmt
from eventswarm.metrics.recovery import COLLAPSE_SHARE

__all__ = ["fault_effect", "summary", "twin_note"]


def summary(m: dict[str, Any], out_dir: Path, result: Any = None) -> str:
    """Return what ``eventswarm run`` prints of a run's metrics ``m``, written to ``out_dir``."""
    ratio = m["radio.delivery_ratio"]
    lines = [
        f"{m['scenario']} (seed {m['seed']}, {m['policy']}): {m['n']} robots, "
        f"{m['duration']:.0f} s simulated in {m['sim.wall_s']:.1f} s",
        f"  t_conv {fmt(m['t_conv'], ' s')} | round trips {m['round_trips']:.1f} | navigation delay "
        f"{fmt(m['navigation_delay.all'], ' s')} (all), {fmt(m['navigation_delay.foragers'], ' s')} (foragers), "
        f"{fmt(m['navigation_delay.per_agent'], ' s')} (per agent, {m['navigation_delay.per_agent_count']} robots)"
        f" | lower bound {fmt(m['lower_bound.round_trip'], ' s')}",
        f"  beacons {m['beacons.final']} ({m['beacons.spurious']} spurious: {m['beacons.spurious_channel']} channel, "
        f"{m['beacons.spurious_motion']} motion, {m['beacons.spurious_other']} other) | foragers {m['foragers.final']}"
        f" | social entropy {fmt(m['entropy.final_normalised'], '', 2)} of random",
        f"  radio: {m['radio.sent']} sent, {m['radio.in_range']} in range, "
        f"{fmt(None if ratio is None else 100 * ratio, ' %')} delivered, {m['radio.collided']} collided, "
        f"{m['radio.lost']} lost, {m['radio.capped']} capped",
        *(_trip_rates(m, result) if result is not None else []),
        *(_effects(m, result) if result is not None else []),
        f"  wrote {out_dir}/",
    ]
    return "\n".join(lines)


def _effects(m: dict[str, Any], result: Any) -> list[str]:
    """Summary lines of what the extensions and the faults of a run did (none if it has neither)."""
    lines = []
    ext = result.scenario.extensions
    if ext.retire_after != float("inf") or ext.move_gain > 0:
        lines.append(
            f"  extensions: {m['beacons.retired']} beacons retired "
            f"({m['beacons.rebeaconed']} of them beacons again) | beacons moved "
            f"{m['beacons.moved_distance']:.2f} m in all"
        )
    killed = 0
    if result.beacons is not None and len(result.beacons):
        killed = int((result.beacons["kind"] == "killed").sum())
    parts = []
    for i in range(len(result.scenario.faults)):
        parts.append(fault_effect(m, i))
    kinds = {f.kind for f in result.scenario.faults}
    if kinds & {"kill-beacons", "failures"}:
        parts.append(f"{killed} beacons killed")
    if parts:
        lines.append(f"  faults: {' | '.join(parts)}")
    lines.extend(twin_note(m, len(result.scenario.faults)))
    return lines


def _trip_rates(m: dict[str, Any], result: Any) -> list[str]:
    """Summary line of the trip rate at the end against its peak, and of the stalled foragers."""
    if m.get("trips.rate_final") is None:
        return []
    run = result.scenario.run
    return [
        f"  trip rate {100 * m['trips.rate_final']:.1f} round trips per 100 s in the last "
        f"{run.rate_window:g} s (peak {100 * m['trips.rate_peak']:.1f}) | "
        f"{m['foragers.stalled']} of {m['foragers.final']} foragers without an arrival in the "
        f"last {run.stall_window:g} s"
    ]


def twin_note(m: dict[str, Any], faults: int) -> list[str]:
    """Return a warning line when the fault-free twin lost its own path (``faults.<i>.twin_collapsed``)."""
    if not any(m.get(f"faults.{i}.twin_collapsed") for i in range(faults)):
        return []
    share = 100 * COLLAPSE_SHARE
    return [
        f"  the twin itself collapsed: its last trip rate is below {share:.0f} % of its peak, "
        "so the measures against it say little of the fault"
    ]


def fault_effect(m: dict[str, Any], i: int) -> str:
    """Return what fault ``i`` cost the run, against its twin, as one summary phrase."""
    kind, at = m[f"faults.{i}.kind"], m[f"faults.{i}.at"]
    lost, share = m[f"faults.{i}.deficit"], m[f"faults.{i}.deficit_share"]
    back, recovered = m[f"faults.{i}.recovery_s"], m[f"faults.{i}.recovered"]
    text = f"{kind} at {at:g} s: "
    if lost is None:
        text += "no twin run (run.fault_twin = false)"
    else:
        # The deficit is negative when the run did more: say which, with the magnitude, and
        # the run's round trips after the fault against the twin's, signed run − twin.
        pct = "" if share is None else f" ({-100 * share:+.0f} %)"
        if lost == 0:
            text += "as many round trips as its twin"
        else:
            more = "fewer" if lost > 0 else "more"
            text += f"{abs(lost):g} {more} round trips than its twin{pct}"
    if kind == "move-target":
        done = (
            f"first round trip to the new target after {back:.1f} s"
            if recovered
            else ("no round trip to the new target by T")
        )
    elif recovered is None:
        return text
    else:
        done = f"recovered in {back:.1f} s" if recovered else "not recovered by T"
        kept = m.get(f"faults.{i}.level_share")
        if kept is not None:
            done += f", level {100 * kept:.0f} % of the time after the first window"
    return f"{text}, {done}"
