"""The metric vocabulary: every key of ``metrics.json`` with its unit, label and meaning.

:data:`METRICS` is the one table of the keys of ``metrics.json``. The result
of a run (:func:`eventswarm.run.simulate`) takes its keys and their order from
it, the labels of the figures (:data:`eventswarm.config.labels.LABELS`) take
their names and units from it, and the table of ``docs/outputs.md`` is written
from it (``python analysis/metric_keys.py --docs``). A key of a fault is
written with ``<i>`` for the index of its ``[[faults]]`` table
(``faults.<i>.deficit``) and is present only for a scenario with faults.

A new metric: compute it in ``eventswarm/metrics/`` from recorded facts, add
its row here (where it goes in the table is where it goes in the result), give
its value in ``eventswarm/run.py`` (``_values``), and regenerate the docs table.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FAULT_KEYS", "METRICS", "METRIC_KEYS", "Metric"]


@dataclass(frozen=True)
class Metric:
    """One key of ``metrics.json``.

    Attributes
    ----------
    key : str
        The dotted key (``faults.<i>.…`` for the keys of each fault).
    unit : str
        Its unit, as ``docs/outputs.md`` gives it in brackets (``""`` for a
        count, a ratio, a name or a flag).
    label : str or None
        Its name on an axis (:func:`eventswarm.config.labels.axis_label`);
        ``None`` for a key no figure draws (the axis then shows the key).
    doc : str
        What it means: its row in the table of ``docs/outputs.md`` (Markdown).
    always : bool
        Present in every run (else only in a run with faults).
    """

    key: str
    unit: str
    label: str | None
    doc: str
    always: bool = True


#: Every key of ``metrics.json``, in the order of a run's result.
METRICS: tuple[Metric, ...] = (
    Metric("seed", "", "seed", "the seed of the run"),
    Metric(
        "seed_entropy",
        "",
        None,
        "entropy of the root `numpy.random.SeedSequence`: every random stream derives from it",
    ),
    Metric("scenario", "", "scenario", "scenario name"),
    Metric(
        "policy",
        "",
        "policy",
        "`self-guided`, `random-walk`, `static`, or the controller's import path or entry-point "
        "name (`docs/controllers.md`)",
    ),
    Metric("n", "", None, "N, robots in the swarm"),
    Metric("duration", "s", None, "T, simulated horizon [s]"),
    Metric(
        "t_conv",
        "s",
        "first round trip t_conv",
        "first time any robot completes a full 𝒮 → 𝒯 → 𝒮 round trip [s]; `null` if none did",
    ),
    Metric(
        "round_trips",
        "",
        "round trips",
        "forager state switches (F₁→F₂ or F₂→F₁) in [t_conv, T], divided by two",
    ),
    Metric(
        "navigation_delay.all",
        "s",
        "navigation delay, all robots",
        "N·(T − t_conv) / `round_trips` [s]: every robot counts, beacons too (the paper's "
        "yellow curve)",
    ),
    Metric(
        "navigation_delay.foragers",
        "s",
        "navigation delay, foragers",
        "time spent as a forager in [t_conv, T], summed over robots, / `round_trips` [s] (the "
        "paper's blue curve). Every stint as a forager counts, also after a retired beacon "
        "turns forager; a robot stopped by a fault stops counting",
    ),
    Metric(
        "navigation_delay.paper",
        "s",
        "navigation delay, paper's formula",
        "the paper's formula (1/N) Σᵢ (T − t_conv)/#tripsᵢ [s]; `null` as soon as one robot "
        "made no trip (beacons never do)",
    ),
    Metric(
        "navigation_delay.per_agent",
        "s",
        "navigation delay, per agent",
        "the paper's per-agent mean (1/\\|𝒜₁\\|) Σ_{i∈𝒜₁} (T − t_conv)/#tripsᵢ [s], over the "
        "robots 𝒜₁ with at least one full round trip (#tripsᵢ ≥ 1, two forager switches) in "
        "[t_conv, T]; a mean of ratios, so at or above the ratio of sums of "
        "`navigation_delay.foragers` for the same robots; `null` if no robot made a round "
        "trip",
    ),
    Metric(
        "navigation_delay.per_agent_count",
        "",
        "robots with a round trip",
        "\\|𝒜₁\\|, the robots `navigation_delay.per_agent` averages",
    ),
    Metric(
        "lower_bound.path_length",
        "m",
        "shortest path L",
        "L, the shortest obstacle-avoiding path between the boundaries of 𝒮 and 𝒯 [m]",
    ),
    Metric(
        "lower_bound.round_trip",
        "s",
        "lower bound 2L/v₀",
        "2L/v₀, the lower bound of the paper's figures [s]",
    ),
    Metric("beacons.final", "", "beacons at T", "beacons at T"),
    Metric(
        "beacons.spurious",
        "",
        "spurious beacons",
        "foragers that became beacons although a robot in state B was within δ of them when "
        "they decided (positions of the last motion step), because they received no beacon "
        "packet in their last window (t − τᵢ, t). It is the sum of the three keys below",
    ),
    Metric(
        "beacons.spurious_channel",
        "",
        "spurious beacons, channel",
        "of these, those that were within δ of a beacon when it sent a beacon packet in the "
        "window, and did not receive it: the reception was lost, collided, capped, "
        "half-duplex, outside a listen window, or still on the air at the decision",
    ),
    Metric(
        "beacons.spurious_motion",
        "",
        "spurious beacons, motion",
        "those that were out of range of every beacon packet sent in the window, although a "
        "beacon now within δ sent one in it: the forager moved into range after the broadcast "
        "(in `sync` mode, this is the one-step lag of the paper's lock-step rule)",
    ),
    Metric(
        "beacons.spurious_other",
        "",
        "spurious beacons, other",
        "the rest: no beacon now within δ sent a packet in the window (for example it became "
        "a beacon at the same instant, or a drifting clock left its tick outside the window)",
    ),
    Metric(
        "beacons.retired",
        "",
        "beacons retired",
        "beacons that turned back into foragers (`extensions.retire_after`); 0 when "
        "retirement is off",
    ),
    Metric(
        "beacons.rebeaconed",
        "",
        "retired robots that became beacons again",
        "of these retirements, those after which the same robot became a beacon again before "
        "T; `beacons.retired` − `beacons.rebeaconed` robots were freed for good. 0 when "
        "retirement is off",
    ),
    Metric(
        "beacons.moved_distance",
        "m",
        "distance moved by beacons",
        "total distance moved by the beacons (`extensions.move_gain`) [m]: the length of each "
        "beacon's path through its positions at its cycles and at T; 0 for static beacons",
    ),
    Metric(
        "beacons.path_distance",
        "m",
        "beacons' median distance to the shortest path",
        "median, over the beacons at T, of the distance of a beacon to the shortest "
        "obstacle-avoiding path from the centre of 𝒮 to the centre of 𝒯 (the polyline of "
        "`lower_bound.path_length`, extended at both ends to the centres) [m]; `null` if "
        "there is no beacon",
    ),
    Metric(
        "beacons.idle_share",
        "",
        "share of beacons no forager came by",
        "share of the beacons at T that no forager came within δ of in the last W = "
        "`run.idle_window` seconds, [T − W, T): a beacon counts as visited if, at one of the "
        "instants of the window one `clock.tau` apart (the rate at which foragers broadcast) "
        "at which it was a beacon, a robot in state F₁ or F₂ was within δ of it (positions of "
        "the last motion step). `null` if there is no beacon",
    ),
    Metric(
        "rewards.arrivals",
        "",
        "arrivals at 𝒮 or 𝒯",
        "foragers' arrivals: state switches F₁→F₂ in 𝒯 and F₂→F₁ in 𝒮 over the whole run "
        "(`round_trips` counts those after t_conv, halved); counted by the compiled "
        "`self-guided` policy from the packets it prepares: `null` for every other controller",
    ),
    Metric(
        "rewards.paid",
        "",
        "arrivals rewarded γ = r",
        "of these, those whose next forager packet carried the goal reward γ = r. In "
        "Algorithm 2's order (docs/model.md §4.1) a forager broadcasts the reward of its new "
        "state from inside the region it reached, so this equals `rewards.arrivals` by "
        "construction, unless a robot is stopped in between (`rewards.processed` is the count "
        "that can differ); `null` as above",
    ),
    Metric(
        "trips.rate_final",
        "1/s",
        "trip rate in the last window",
        "trip rate in the last window of W = `run.rate_window` seconds (100 s by default), (T "
        "− W, T]: round trips (half the F₁↔F₂ switches in it) per second [1/s]; ×100 for "
        "round trips per 100 s",
    ),
    Metric(
        "trips.rate_peak",
        "1/s",
        "largest trip rate of a window",
        "the largest trip rate of the windows (T − kW, T − (k − 1)W], k = 1 … ⌊T/W⌋, aligned "
        "on T (one window (0, T] if T < W; the remainder at the start of the run is left out) "
        "[1/s]. A run whose `trips.rate_final` is far below its `trips.rate_peak` has lost "
        "its path; see `docs/long-runs.md`",
    ),
    Metric(
        "rewards.processed",
        "",
        "arrivals whose reward a beacon processed",
        "of the arrivals paid, those whose packet with γ = r at least one beacon processed: "
        "took into its weight update at a cycle (a reception lost, collided, capped, "
        "superseded in the beacon's window by a later packet of the same forager, or still "
        "unread at T does not count). It can fall below `rewards.paid` on any channel, far "
        "below on a lossy one; `null` as above",
    ),
    Metric(
        "weights.fixed_point",
        "",
        "fixed point ω* = r/(1 − λ)",
        "ω* = r/(1 − λ), the fixed point of the weight update `eq:wupdate` linearised in a "
        "goal region (Δ = r + λω; `eventswarm.model.equations.weight_fixed_point`); 5 for "
        "Table I's r = 1, λ = 0.8; `null` for λ = 1 or for a controller whose beacons show no "
        "weights (`Controller.shows_weights`)",
    ),
    Metric(
        "weights.time_constant_s",
        "s",
        "time constant τ/(ρ(1 − λ))",
        "T_c·τ = τ/(ρ(1 − λ)) [s], the time constant of that linearised update at one update "
        "per τ (500 s for Table I); a beacon updates ω^s only in the cycles it hears a "
        "forager of state s, so its weight moves more slowly than this; `null` if ρ(1 − λ) = "
        "0 or as above",
    ),
    Metric(
        "weights.max_over_fixed_point",
        "",
        "largest beacon weight / ω*",
        "the largest ω^F₁ or ω^F₂ of a beacon at T over ω*: how far the weights are from "
        "their fixed point (the linear prediction from ω = 0 is 1 − e^{−t/T_c}, 0.55 at t = "
        "400 s with Table I); `null` if there is no beacon or no fixed point",
    ),
    Metric("foragers.final", "", "foragers at T", "foragers (F₁ or F₂) at T"),
    Metric(
        "foragers.stalled",
        "",
        "foragers without an arrival in the last window",
        "of these, those without an arrival in 𝒮 or 𝒯 in the last W = `run.stall_window` "
        "seconds (100 s by default): their last entry in the trip log (their last arrival, or "
        "their release or retirement if they made none since) is before T − W",
    ),
    Metric(
        "entropy.final",
        "m·bit",
        "social entropy at T",
        "hierarchic social entropy of the foragers at T [m·bit]",
    ),
    Metric(
        "entropy.final_normalised",
        "",
        "social entropy at T / random",
        "the same divided by the mean entropy of as many uniform random points in free space",
    ),
    Metric("radio.sent", "", "packets sent", "packets broadcast"),
    Metric(
        "radio.in_range",
        "",
        "receptions in range",
        "receptions attempted: one per packet and robot within range δ of its sender",
    ),
    Metric(
        "radio.delivered",
        "",
        "receptions delivered",
        "receptions received (and handed to the robot)",
    ),
    Metric(
        "radio.half_duplex",
        "",
        "receptions lost, half-duplex",
        "receptions lost because the receiver was transmitting",
    ),
    Metric(
        "radio.not_listening",
        "",
        "receptions lost, not listening",
        "receptions lost because they did not fall wholly inside a listen window",
    ),
    Metric(
        "radio.collided",
        "",
        "receptions collided",
        "receptions lost to an overlapping reception at the same receiver",
    ),
    Metric(
        "radio.lost",
        "",
        "receptions lost",
        "receptions lost by the loss model, or stopped by a `blackout` fault",
    ),
    Metric(
        "radio.capped",
        "",
        "receptions capped",
        "receptions received but beyond `algorithm.max_signals` in a window",
    ),
    Metric(
        "radio.backoffs",
        "",
        "carrier-sense backoffs",
        "carrier-sense backoffs taken (`radio.csma`)",
    ),
    Metric(
        "radio.csma_dropped",
        "",
        "packets dropped by carrier sense",
        'packets dropped after `radio.max_retries` busy backoffs (`radio.csma_fallback = "drop"`)',
    ),
    Metric(
        "radio.delivery_ratio",
        "",
        "delivery ratio",
        "`radio.delivered / radio.in_range`; `null` with no reception",
    ),
    Metric("sim.cycles", "", "robot cycles", "robot cycles simulated"),
    Metric(
        "sim.wall_s",
        "s",
        "wall-clock time",
        "wall-clock time of the simulation [s], the fault-free twin's included "
        "(`run.fault_twin`): the only key that differs between two runs of the same scenario "
        "and seed",
    ),
    Metric(
        "faults.<i>.kind",
        "",
        None,
        "kind of the i-th `[[faults]]` table (from 0); present only for scenarios with faults",
        always=False,
    ),
    Metric("faults.<i>.at", "s", "time of fault <i>", "its time [s]", always=False),
    Metric(
        "faults.<i>.rate_before",
        "1/s",
        "trip rate before fault <i>",
        "trip rate over the window W = `window` before it, (at − W, at]: round trips (half "
        "the F₁↔F₂ switches) per second [1/s]; the same in the run and its twin; `null` if at "
        "= 0",
        always=False,
    ),
    Metric(
        "faults.<i>.deficit",
        "",
        "round trips lost to fault <i>",
        "round trips of the run's *twin* (the same scenario and seed with no faults, run by "
        "`simulate` after the run) minus those of the run at t ≥ at, each counted as half its "
        "F₁↔F₂ switches at t ≥ at; the two trip logs are the same before `at`, so this is "
        "also the difference over the whole run; a multiple of 0.5, negative if the run did "
        "more; `null` with `run.fault_twin = false`",
        always=False,
    ),
    Metric(
        "faults.<i>.deficit_share",
        "",
        "share of the round trips lost to fault <i>",
        "`deficit` divided by the twin's round trips at t ≥ at; `null` if the twin has none, "
        "or with `run.fault_twin = false`",
        always=False,
    ),
    Metric(
        "faults.<i>.recovery_s",
        "s",
        "recovery time after fault <i>",
        "t_r − at [s] for the first t_r ≥ at + W from which the run's trailing trip rate over "
        "(t − W, t] stays at or above `recover` times the twin's at every t of [t_r, T), if T "
        "− t_r ≥ W; only windows wholly after the fault are tested (a window that straddles "
        "it holds pre-fault legs, the same in both runs), so the least value is W; a window "
        "in which the twin ends no leg counts as level (the run cannot be behind it); for "
        "`move-target`, instead the time from `at` to the first round trip to the new 𝒯 begun "
        "after it (no twin needed); `null` if the run is not level at T, or has been for less "
        "than W (censored), or with `run.fault_twin = false`. See `docs/extensions.md`",
        always=False,
    ),
    Metric(
        "faults.<i>.recovered",
        "",
        "recovered from fault <i> by T",
        "`true` if `recovery_s` has a value, `false` if it is censored (not recovered by T); "
        "`null` with `run.fault_twin = false`, except for `move-target`",
        always=False,
    ),
    Metric(
        "faults.<i>.level_share",
        "",
        "share of the time level with the twin after fault <i>",
        "share of the time t in [at + W, T) at which the run is level with its twin (its "
        "trailing trip rate at or above `recover` times the twin's, as for `recovery_s`); "
        "`null` if at + W ≥ T, for `move-target`, or with `run.fault_twin = false`",
        always=False,
    ),
    Metric(
        "faults.<i>.twin_collapsed",
        "",
        "fault <i>'s twin lost its path",
        "`true` if the fault-free twin lost its own path: its trip rate in the last window of "
        "W = `run.rate_window` seconds, (T − W, T], is below 0.5 of the largest of its "
        "windows (as `trips.rate_final` < 0.5 · `trips.rate_peak` of the twin). The measures "
        "against such a twin say little of the fault: a run can then do as well as its twin, "
        "or better, for reasons that have nothing to do with it. The same value for every "
        "fault of a run; `null` with `run.fault_twin = false`. See `docs/long-runs.md`",
        always=False,
    ),
)

#: Keys present in every ``metrics.json``, in the order of a run's result.
METRIC_KEYS: tuple[str, ...] = tuple(m.key for m in METRICS if m.always)

#: Keys of each fault, ``faults.<i>.<name>``, in the order of a run's result.
FAULT_KEYS: tuple[str, ...] = tuple(m.key for m in METRICS if not m.always)
