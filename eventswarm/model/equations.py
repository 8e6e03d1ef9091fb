r"""The equations of the self-guided swarm, as pure functions.

Each function implements one equation of Section III of Adams, Jarne Ornia &
Mazo, "A Self-Guided Approach for Navigation in a Minimalistic Foraging
Robotic Swarm", and is named after it; the LaTeX label of the equation is
given in its docstring. Nothing here knows about SimPy, the radio or
geometry: arguments are plain numbers and sequences, so every equation can
be checked against the paper's formula in isolation (``tests/model/test_equations.py``).

The same functions are compiled into the robot's event (:mod:`eventswarm.swarm.cycle`):
their bodies use only what numba compiles (loops, indexing, ``math``), and a
sequence argument may be a list or a numpy array.

Each function handles one state s at a time; state codes come from
:mod:`eventswarm.model.states`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Union

from eventswarm.core.jit import jitable
from eventswarm.core.numeric import hypot
from eventswarm.model.states import BEACON, F1, F2

__all__ = [
    "in_disc",
    "beacon_velocity",
    "beacon_velocity_sum",
    "dead_band",
    "decayed_gain",
    "may_become_beacon",
    "exploration_heading",
    "guidance",
    "guidance_vector",
    "guide_update",
    "noisy_velocity",
    "noisy_weight",
    "reward",
    "reward_gamma",
    "transition",
    "turnaround",
    "weight_fixed_point",
    "weight_linear_response",
    "weight_time_constant",
    "weight_update",
    "wrap_angle",
]


@jitable
def in_disc(x: Any, y: Any, cx: float, cy: float, r2: float) -> Any:
    """Whether (x, y) lies in the closed disc of centre (cx, cy) and squared radius ``r2``.

    ``x`` and ``y`` are floats (a bool is returned) or arrays (an array of
    bools, one per point).

    The one test of x ∈ 𝒮 and x ∈ 𝒯 (the regions are discs), for the compiled cycle, the Python
    policies and the arena alike; on arrays of x and y it tests every point.
    """
    dx, dy = x - cx, y - cy
    return dx * dx + dy * dy <= r2


if TYPE_CHECKING:
    from numpy.typing import NDArray

#: A 2-D vector as a pair of floats; the hot path of a robot's cycle works on
#: a handful of values, where plain floats are several times faster than numpy.
Vec = tuple[float, float]
#: Numbers of the signals heard: a sequence, or a numpy array in the kernels.
Floats = Union[Sequence[float], "NDArray"]
#: Vectors of the signals heard: pairs, or the rows of an (m, 2) array.
Vecs = Union[Sequence[Vec], "NDArray"]


@jitable
def transition(state: int, heard_beacon: bool, in_nest: bool, in_target: bool) -> int:
    r"""Next state s_a(k+1) of a robot (``eq:statetrans``).

    .. math::
        s_a(k+1) = B        \text{ if no beacon } b \text{ has } x_b(k) \in \mathcal{D}_a(k),
        F_1 \text{ if } s_a(k)=F_2 \wedge x_a(k)\in\mathcal{S},
        F_2 \text{ if } s_a(k)=F_1 \wedge x_a(k)\in\mathcal{T},
        s_a(k) \text{ else.}

    The cases are tried in the paper's order. A beacon stays a beacon (the
    paper does not consider B → F transitions in its main algorithm).

    Parameters
    ----------
    state : int
        s_a(k), one of ``BEACON``, ``F1``, ``F2``.
    heard_beacon : bool
        Whether the robot knows of a beacon in its region 𝒟_a(k). In eventswarm
        this is "received at least one beacon packet in the last window", so
        an imperfect channel can make it false although a beacon is in range.
    in_nest, in_target : bool
        x_a(k) ∈ 𝒮 and x_a(k) ∈ 𝒯.

    Returns
    -------
    int
        s_a(k+1).
    """
    if state == BEACON:
        return BEACON
    if not heard_beacon:
        return BEACON
    if state == F2 and in_nest:
        return F1
    if state == F1 and in_target:
        return F2
    return state


@jitable
def reward_gamma(state: int, in_nest: bool, in_target: bool, r: float) -> float:
    r"""Immediate reward γ^s_f(k) (the equation after ``eq:rew``).

    γ = r if (s = F₁ ∧ x ∈ 𝒮) or (s = F₂ ∧ x ∈ 𝒯), else 0: a forager rewards
    the weights of its own state in the region it has just left.
    """
    if (state == F1 and in_nest) or (state == F2 and in_target):
        return r
    return 0.0


@jitable
def reward(
    state: int, in_nest: bool, in_target: bool, heard_weights: Floats, lam: float, r: float
) -> float:
    r"""Reward Δ^s_f(k) a forager broadcasts (``eq:rew``).

    .. math:: \Delta^s_f(k) = \gamma^s_f(k) + \lambda \max_{b\in\mathcal{B}_f(k)} \tilde\omega^s_b(k,\sigma)

    Parameters
    ----------
    state : int
        s = s_f(k), ``F1`` or ``F2``.
    in_nest, in_target : bool
        Whether the forager is in 𝒮 / 𝒯.
    heard_weights : sequence of float
        The noisy weights ω̃^s_b of the state s received from the beacons heard.
    lam : float
        λ, the discount factor.
    r : float
        r, the reward of γ.

    Returns
    -------
    float
        Δ^s_f(k). With no beacon heard the max term is taken as 0.
    """
    top = 0.0
    for k in range(len(heard_weights)):
        if k == 0 or heard_weights[k] > top:
            top = heard_weights[k]
    return reward_gamma(state, in_nest, in_target, r) + lam * top


@jitable
def weight_update(w: float, deltas: Floats, rho: float) -> float:
    r"""Beacon weight update ω^s_b(k+1) (``eq:wupdate``).

    .. math:: \omega^s_b(k+1) = (1-\rho)\,\omega^s_b(k) + \rho\,\frac{1}{|\mathcal{F}^s_b|}\sum_{f} \Delta^s_f(k)

    With no forager of state s heard (``deltas`` empty) the weight is kept.
    """
    m = len(deltas)
    if m == 0:
        return w
    total = 0.0
    for k in range(m):
        total += deltas[k]
    return (1.0 - rho) * w + rho * (total / m)


def weight_fixed_point(r: float, lam: float) -> float | None:
    r"""Return the fixed point ω* of ``eq:wupdate`` linearised in a goal region.

    A beacon in the region its foragers seek hears rewards Δ = γ + λ·max ω
    with γ = r; taking the largest weight heard as its own,

    .. math:: \Delta = r + \lambda\,\omega \;\Rightarrow\;
              \omega^* = (1-\rho)\,\omega^* + \rho\,(r + \lambda\,\omega^*)
              \;\Rightarrow\; \omega^* = \frac{r}{1-\lambda}.

    Beacons outside the goal regions hear discounted rewards and stay below
    it. ``None`` for λ = 1 (no fixed point: the weight grows without bound).
    """
    return None if lam >= 1.0 else r / (1.0 - lam)


def weight_time_constant(rho: float, lam: float) -> float | None:
    r"""Return the time constant of the linearised ``eq:wupdate`` in updates, T_c = 1/(ρ(1 − λ)).

    With Δ = r + λω each update maps ω − ω* to (1 − ρ(1 − λ))(ω − ω*), so the
    distance to the fixed point shrinks by e in about 1/(ρ(1 − λ)) updates
    (exactly −1/ln(1 − ρ(1 − λ)), 499.5 rather than 500 for Table I's
    ρ = 0.01, λ = 0.8). A beacon updates ω^s only at the cycles in which it
    heard a forager of state s, so in seconds this is a lower bound of
    T_c·τ. ``None`` if ρ(1 − λ) = 0 (the weight does not move).
    """
    rate = rho * (1.0 - lam)
    return None if rate <= 0.0 else 1.0 / rate


def weight_linear_response(t: float, w_star: float, t_c: float) -> float:
    r"""Return ω(t) of the linearised ``eq:wupdate`` from ω(0) = 0, ω*(1 − e^{−t/T_c}).

    ``t`` and ``t_c`` in the same unit (updates, or seconds with one update per τ).
    """
    return w_star * (1.0 - math.exp(-t / t_c))


@jitable
def guide_update(u: Vec, velocities: Vecs, rho: float) -> Vec:
    r"""Beacon guide-vector update u^s_b(k+1) (``eq:nupdate``).

    .. math:: \mathbf u^s_b(k+1) = (1-\rho)\,\mathbf u^s_b(k) - \rho\,\frac{1}{|\mathcal{F}^s_b|}\sum_f \tilde{\mathbf v}_f(k,\sigma)

    The minus sign makes u^{F₁} point back towards 𝒮 (the way F₁ foragers came
    from) and u^{F₂} towards 𝒯. With no forager heard, u is kept.

    Parameters
    ----------
    u : (float, float)
        u^s_b(k).
    velocities : sequence of (float, float)
        Noisy velocities ṽ_f of the foragers of state s heard.
    rho : float
        ρ, the learning rate.
    """
    m = len(velocities)
    if m == 0:
        return u
    sx = sy = 0.0
    for k in range(m):
        sx += velocities[k][0]
        sy += velocities[k][1]
    sx /= m
    sy /= m
    return ((1.0 - rho) * u[0] - rho * sx, (1.0 - rho) * u[1] - rho * sy)


@jitable
def noisy_weight(w: float, mu: float) -> float:
    r"""Disturbed weight ω̃^s_b(k, σ) = |μ_k| ω^s_b(k), μ_k ~ N(1, σ²).

    The equation after ``eq:dynbeac``; eventswarm draws one μ per reception.
    """
    return abs(mu) * w


@jitable
def noisy_velocity(v: Vec, mu: float) -> Vec:
    r"""Disturbed velocity ṽ_f(k, σ) = D(μ_k, μ_k) v_f(k), μ_k ~ N(1, σ²).

    The equation after ``eq:dynbeac``; one μ per reception scales both components.
    """
    return (mu * v[0], mu * v[1])


@jitable
def guidance_vector(weights: Floats, guides: Vecs, v0: float, w_min: float) -> Vec:
    r"""Guidance vector v̂^s_f(k) (the equation before ``eq:prv``).

    .. math:: \hat{\mathbf v}^s_f(k) = v_0 \left\langle \sum_{b\in\mathcal B_f(k)} \tilde\omega^{\bar s}_b(k,\sigma)\, \mathbf u^{\bar s}_b(k) \right\rangle

    Parameters
    ----------
    weights : sequence of float
        ω̃^{s̄}_b of the beacons heard, for the opposite state s̄.
    guides : sequence of (float, float)
        u^{s̄}_b of the same beacons (as many as ``weights``).
    v0 : float
        v₀, the speed.
    w_min : float
        If every ω̃ < w_min (the largest weight heard is below it), or the
        weighted sum is the zero vector, the guidance is undefined and
        ``None`` is returned; the caller then takes a random move, as the
        authors' code does.

    Returns
    -------
    (float, float) or None
    """
    m = len(weights)
    top = 0.0
    for k in range(m):
        if k == 0 or weights[k] > top:
            top = weights[k]
    if m == 0 or top < w_min or top <= 0.0:
        return (math.nan, math.nan)
    # Weights relative to the largest: the direction is the same, and the
    # products stay out of the subnormal range whatever the scale.
    tx = ty = 0.0
    for k in range(m):
        tx += (weights[k] / top) * guides[k][0]
        ty += (weights[k] / top) * guides[k][1]
    # Divide by the larger component first: for tiny (subnormal) sums,
    # hypot alone loses the precision the unit vector needs.
    big = max(abs(tx), abs(ty))
    if big == 0.0:
        return (math.nan, math.nan)
    tx, ty = tx / big, ty / big
    norm = hypot(tx, ty)
    return (v0 * (tx / norm), v0 * (ty / norm))


def guidance(weights: Floats, guides: Vecs, v0: float, w_min: float) -> Vec | None:
    """Guidance vector v̂^s_f(k) of :func:`guidance_vector`, or None where it is undefined."""
    g = guidance_vector(weights, guides, v0, w_min)
    return None if math.isnan(g[0]) else g


@jitable
def wrap_angle(alpha: float) -> float:
    """Wrap an angle to [−π, π)."""
    wrapped = (alpha + math.pi) % (2.0 * math.pi) - math.pi
    # Just below −π the modulo rounds up to 2π, which would give +π.
    return -math.pi if wrapped >= math.pi else wrapped


@jitable
def exploration_heading(alpha: float, alpha_u: float) -> float:
    r"""Heading of an exploration move, α̃ = α + α_u (``eq:prv``).

    With probability ε a forager moves with v₀(cos α̃, sin α̃); eventswarm
    draws α_u ~ N(0, ``algorithm.turn_std``²), wrapped (the authors' choice;
    its density is positive on all of (−π, π], as Proposition 1 requires).
    """
    return wrap_angle(alpha + alpha_u)


@jitable
def uniform_turn(u01: float) -> float:
    """Return an exploration turn α_u uniform on (−π, π] from a draw ``u01`` of U[0, 1).

    The density Proposition 1 leans on: every heading is equally likely
    after one exploration move (``algorithm.turn = "uniform"``).
    """
    return math.pi * (1.0 - 2.0 * u01)


@jitable
def arrival_velocity(vx: float, vy: float, rule: int) -> Vec:
    """Return the ṽ an arrival packet carries, from the inbound velocity (vx, vy).

    ``rule`` 0 (``"inbound"``, Algorithm 2 read literally): the velocity
    travelled up to the check, which reached the goal; 1 (``"none"``): the
    zero vector; 2 (``"outbound"``): the velocity after the turnaround of
    ``eq:v2``, −(vx, vy).
    """
    if rule == 1:
        return (0.0, 0.0)
    if rule == 2:
        return (-vx, -vy)
    return (vx, vy)


@jitable
def turnaround(alpha: float) -> float:
    r"""Heading after a change of foraging state, v(k+1) = −v(k) (``eq:v2``)."""
    return wrap_angle(alpha + math.pi)


@jitable
def _capped(vx: float, vy: float, v_max: float) -> Vec:
    """Return (vx, vy) scaled down to speed ``v_max`` if it is faster; the direction is kept."""
    speed = hypot(vx, vy)
    if speed > v_max:
        return vx * v_max / speed, vy * v_max / speed
    return vx, vy


@jitable
def beacon_velocity(u1: Vec, u2: Vec, k: float, v_max: float) -> Vec:
    r"""Velocity of a moving beacon, v_b = k (û^{F₁} + û^{F₂}), its speed capped at ``v_max``.

    The extension of Section VI ("beacons move to more transited areas"), in
    the form of the authors' prototype (``extensions.move_rule = "bisector"``):
    the beacon moves along the bisector of its two normalised guide vectors
    û = u / ‖u‖ (a zero u contributes nothing), with gain ``k`` [m/s]. The
    speed ‖v_b‖ is at most ``v_max`` [m/s]; the direction is kept.
    """
    bx = by = 0.0
    for ux, uy in (u1, u2):
        norm = hypot(ux, uy)
        if norm > 0.0:
            bx += ux / norm
            by += uy / norm
    return _capped(k * bx, k * by, v_max)


@jitable
def beacon_velocity_sum(u1: Vec, u2: Vec, k: float, v_max: float) -> Vec:
    r"""Velocity of a moving beacon, v_b = k (u^{F₁} + u^{F₂}), its speed capped at ``v_max``.

    ``extensions.move_rule = "sum"``: the guide vectors are not normalised,
    so the speed grows with the evidence (‖u^s‖ grows from 0 towards the
    foragers' speed v₀ as consistent forager packets arrive, eq:nupdate) and
    vanishes where foragers cross the beacon straight through
    (u^{F₁} = −u^{F₂}). The gain ``k`` has no unit; ``v_max`` is in m/s.
    """
    return _capped(k * (u1[0] + u2[0]), k * (u1[1] + u2[1]), v_max)


@jitable
def dead_band(v: Vec, band: float) -> Vec:
    """Return ``v``, or the zero vector if its speed ‖v‖ is below ``band`` [m/s].

    ``extensions.move_dead_band``: a beacon whose guide vectors nearly cancel
    stands still instead of drifting at a small speed for ever.
    """
    if hypot(v[0], v[1]) < band:
        return 0.0, 0.0
    return v


@jitable
def decayed_gain(k: float, age: float, decay: float) -> float:
    """Return the gain k·exp(−age/decay) of a beacon ``age`` seconds old (``extensions.move_decay``).

    With ``decay`` infinite the gain stays ``k``: a beacon settles only with a finite one.
    """
    if decay == math.inf:
        return k
    return k * math.exp(-age / decay)


@jitable
def may_become_beacon(t: float, hold_until: float) -> bool:
    """Whether a forager that hears no beacon at time ``t`` becomes one (``eq:statetrans``, first case).

    ``hold_until`` is the end of its hold (``extensions.retire_hold``): a
    retired beacon stays a forager until then, even where it hears no
    beacon. For every other robot it is −∞.
    """
    return t >= hold_until
