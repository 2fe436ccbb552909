"""The one event-driven driver of every formulation (servo, forward under any controller,
either contact model).

A formulation (:class:`pinmm.formulations.base.Formulation`) gives ``rhs(t, s, mode)``, its
event functions for a mode (:class:`pinmm.system.events.EventFunction`), ``start`` (the
initial mode, with a wheel airborne at t = 0 as an initial event) and ``switch`` (the new mode
and state after an event). The mode is an immutable value handed to the right-hand side; the
driver keeps it, the formulation never does.

Each segment (one mode) runs one of the steppers of :mod:`pinmm.integrate.steppers` (scipy's
``LSODA``, ``DOP853``, ``RK45``, ``Radau``, ``BDF``, and VODE's ``Adams``) step by step up to
t_end. At every accepted step each event function is evaluated at the step's end. The cheap ones (the wheel loads and gaps) also get
their slope there (a backward difference on the step's interpolant), and where a crossing may
lie in the step or the Hermite cubic through the values and slopes at both ends dips (below
half the lower end value), they are scanned on ``SCAN_POINTS`` interior points of the
interpolant, with a parabola through the lowest sample and its neighbours and two finer scans
about it: a function that dips below zero and comes back inside one step is found. The first
crossing is located by Brent's method on the interpolant; the run switches mode and restarts
there, or stops. A function that starts a segment at 0 (a new flight's gap) is armed only once
it has been above its noise floor. Switches that make no progress (chattering) stop the run.
Output samples come from the dense output, so ``dt`` changes what is written, never what
happens.

The steps are taken in batches (up to ``BATCH``, fewer where a function may soon reach 0):
the functions are evaluated at the ends of a batch's steps together, on arrays where a group
has ``values`` (or ``ends``: the servo margin, checked at every step's end only), and the tests
above that need no more than the ends' values and slopes run on arrays over the batch; only
a step that may hold a crossing or a dip goes through the scalar check (and its scans) in
turn. The steps of a batch past an event are discarded, so the
results are those of a check after every step (to the last bit: tests/test_driver_batches.py).
The samples of the LSODA and Adams steps are read from their Nordsieck histories in stacked
products (the same bits as step by step).

When a step fails, or the right-hand side raises (the arm out of reach, a controller fault, the
coupled system singular), the interval from the last accepted step is integrated again with
DOP853 at rtol 1e-10 with the same event checks, over ten of the last accepted steps: an event
before the failure is located and handled; a second failure stops the run with the
formulation's reason; past that interval the user's integrator takes over again.
"""

from __future__ import annotations

import bisect
import functools
import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

from ..errors import ReachError, SingularityError
from .steppers import INTEGRATORS, Nordsieck

__all__ = ["INTEGRATORS", "Trajectory", "integrate", "SCAN_POINTS", "hermite_min"]

#: Interior points of each accepted step at which the cheap event functions are scanned.
SCAN_POINTS = 6
#: Tolerances of the re-integration after a failed step.
_RETRY_RTOL, _RETRY_ATOL = 1e-10, 1e-12
_NODES = np.arange(1, SCAN_POINTS + 1) / (SCAN_POINTS + 1)
_EPS = np.finfo(float).eps
#: The backward difference on a step's interpolant that gives an event function's slope at
#: the step's end, as a fraction of the step.
_SLOPE_STEP = 1e-3
#: Switches in a row, each less than _STALL [s] (relative) after the last, that stop a run as
#: chattering (the mode cannot settle).
MAX_STALLED_EVENTS = 20
_STALL = 1e-12

_SWITCHES = ("saturated", "released")
#: Points of the fine scan about a possible dip.
_FINE = 24
#: Absolute tolerance [s] of an event's time.
_XTOL = 1e-13
#: The most accepted steps taken before their event functions are evaluated (together).
BATCH = 256
#: The fewest steps of a batch at which a group's ``ends`` (its values on arrays, the same
#: bits) replace its ``value`` step by step (below, the arrays' fixed cost is the larger).
ENDS_MIN = 24


def _cut(t):
    """The last sample time a step ending at t [s] (a float or an array) takes: t and the
    samples within a few ulps above it (a grid time the step's end rounds just below)."""
    return t * (1 + 4 * _EPS) + 1e-300


@dataclass
class Trajectory:
    """Sampled states of one integration.

    Attributes:
        t: sample times (N,) [s]. S: states (N, n_base + 2): the formulation's n_base entries,
        then the heights Z1, Z2 [m] of airborne wheels with damping (nan otherwise).
        airborne: (N, 2) bool, the contact mode of each sample. status, message: why it
        ended. stop_time: the located time [s] of a stopping event (None if it ran to the
        end). margin_at_stop: the servo margin there. events: the located contact events
        [(t [s], wheel (0 rear, 1 front), "lift-off" | "touchdown")], a wheel airborne at
        t = 0 as a lift-off at 0. switches: the located torque-limit switches [(t [s], joint
        (1-based), "saturated" | "released")]. steps: accepted integrator steps.
    """

    t: np.ndarray
    S: np.ndarray
    airborne: np.ndarray
    status: str
    message: str
    stop_time: float | None = None
    margin_at_stop: float | None = None
    events: list = field(default_factory=list)
    switches: list = field(default_factory=list)
    steps: int = 0


def _nordsieck_samples(entries, grid):
    """The samples of the steps ``entries`` ((interpolant, k, j, t_cut, airborne), their
    :class:`Nordsieck` interpolants of one order and state size, as many samples j - k each)
    in one stacked product (:func:`_nordsieck_at`, the bits of step by step): (the grid
    indices (B m,), the states (B m, n))."""
    k = np.array([e[1] for e in entries])
    idx = k[:, None] + np.arange(entries[0][2] - entries[0][1])
    T = np.minimum(grid[idx], np.array([e[3] for e in entries])[:, None])
    X = _nordsieck_at([e[0] for e in entries], T)
    return idx.ravel(), X.transpose(0, 2, 1).reshape(idx.size, -1)


class _Samples:
    """The output samples of one run: the grid samples from index 0 up to the last one
    reached, each read from the interpolant of the step it falls in (all at once, when the
    trajectory is laid out)."""

    def __init__(self, prob, grid: np.ndarray, s0: np.ndarray, mode, progress):
        """prob: the formulation; grid: the sampling times [s]; s0, mode: the state and mode
        at grid[0] = 0; progress: an object with ``update(n)`` or None."""
        self.prob, self.grid, self.progress = prob, grid, progress
        self._times = grid.tolist()
        #: the steps' samples: (interpolant, k, j, t_cut, airborne) for the grid indices
        #: k..j-1, at min(t, t_cut)
        self._pending: list = [(lambda t, s0=np.asarray(s0, dtype=float): s0[:, None], 0, 1,
                                0.0, mode.airborne)]

    def upto(self, k: int, t_cut: float, dense, mode) -> int:
        """Take the grid samples from index k to the last one <= t_cut [s] from the step's
        interpolant ``dense`` (read later, all at once); the next index."""
        j = bisect.bisect_right(self._times, _cut(t_cut), k)
        if j > k:
            self._pending.append((dense, k, j, t_cut, mode.airborne))
            if self.progress is not None:
                self.progress.update(j - k)
        return j

    def upto_steps(self, k: int, T1, taken, j: int, e: int, mode) -> tuple:
        """:meth:`upto` for the steps j .. e - 1 of a batch (``taken``: their (end [s], state,
        interpolant), ending at T1 [s]) in turn, the same indices: (the step after the last
        one taken, at most e, the next grid index); the steps stop at the one that reaches
        the grid's end."""
        ends = np.searchsorted(self.grid, _cut(T1[j:e]), side="right").tolist()
        pending, size, air, i = self._pending, self.grid.size, mode.airborne, j
        for i, jk in enumerate(ends, start=j):
            if jk > k:
                pending.append((taken[i][2], k, jk, taken[i][0], air))
                if self.progress is not None:
                    self.progress.update(jk - k)
                k = jk
                if k >= size:
                    break
        return i + 1, k

    def trajectory(self, status, message, stop_time=None, margin=None, events=(),
                   switches=(), steps=0) -> Trajectory:
        """The :class:`Trajectory` of the samples (the airborne wheels' heights in their
        columns), ended with ``status``, ``message``, ``stop_time`` [s], ``margin``, the
        ``events``, ``switches`` and the number of accepted ``steps``. Each step's samples
        are read from its interpolant in one call (the products of the interpolant, and so
        the samples' last bits, do not depend on how the samples are gathered)."""
        n, grid, pending = self.prob.n_base, self.grid, self._pending
        K = pending[-1][2]
        S = np.full((K, n + 2), np.nan)
        modes = np.zeros((K, 2), dtype=bool)
        wheels: dict = {}
        groups: dict = {}
        run_start, run_air = 0, pending[0][4]  # the runs of samples in one mode
        for entry in pending:
            dense, k, j, _, air = entry
            if air not in wheels:
                wheels[air] = [n + w for w in self.prob.contact.state_wheels(air)]
            if air != run_air:
                modes[run_start:k] = run_air
                run_start, run_air = k, air
            if type(dense) is Nordsieck:  # gathered: same order, state size, count, mode
                groups.setdefault((dense.p.size, dense.yh.shape[0], j - k, air),
                                  []).append(entry)
                continue
            X = np.asarray(dense(np.minimum(grid[k:j], entry[3])),
                           dtype=float).reshape(-1, j - k)
            S[k:j, :n] = X[:n].T
            for i, col in enumerate(wheels[air]):
                S[k:j, col] = X[n + i]
        modes[run_start:K] = run_air
        for (p, m, _, air), entries in groups.items():
            rows, X = _nordsieck_samples(entries, grid)
            S[rows, :n] = X[:, :n]
            for i, col in enumerate(wheels[air]):
                S[rows, col] = X[:, n + i]
        return Trajectory(grid[:K].copy(), S, modes, status, message, stop_time, margin,
                          list(events), list(switches), steps)


def _what(ev) -> str:
    """What an event concerns, in words: "the rear wheel", "joint 2", ..."""
    if ev.kind in ("lift-off", "touchdown"):
        return f"the {('rear', 'front')[ev.index]} wheel"
    return f"joint {ev.index}"


def _root(g, lo: float, hi: float, glo: float, ghi: float) -> float:
    """The crossing [s] of g in [lo, hi] by Brent's method, with the bracket's values glo > 0
    >= ghi as the scan saw them (the interpolant at a step's start may differ from the
    accepted state in the last bits); lo itself where lo = hi (an event at a step's start)."""
    if lo == hi:
        return lo

    def f(tau):
        return glo if tau == lo else ghi if tau == hi else g(tau)
    te = brentq(f, lo, hi, xtol=_XTOL, rtol=4 * _EPS)
    # the new mode starts past the crossing (g <= 0): a wheel lifts off with its load <= 0,
    # so that its gap grows from 0 instead of dipping by the root's tolerance
    while te < hi and f(te) > 0.0:
        te = min(hi, te + _XTOL)
    return te


def _brackets(ts, G, armed, floors):
    """Per row of G (k, M), sampled at the times ts (M,) [s]: (lo, hi, g(lo), g(hi)) of the
    first fall from > 0 to <= 0, or, where every sample after the first is > 0 and the parabola
    through the lowest interior sample and its neighbours reaches <= 0, ("dip", i); None where
    neither. Also the rows' armed flags after the step.

    A row is armed once it has been above its floor (k,) [its unit] (``armed``: before ts[0]):
    a function that starts a segment at 0 (the gap of a wheel that has just lifted off, the load
    of an undamped wheel that has just landed) does not fire on its rounding noise about 0. One
    that goes below minus its floor before it was ever armed fires at its last sample > 0 (or at
    ts[0]): it left 0 downwards."""
    k, M = G.shape
    above = G > floors[:, None]
    armed_at = np.where(armed, 0, np.where(above.any(axis=1), np.argmax(above, axis=1), M))
    pos = G > 0.0
    fall = pos[:, :-1] & ~pos[:, 1:] & (np.arange(M - 1)[None, :] >= armed_at[:, None])
    below = G < -floors[:, None]
    first_below = np.where(below.any(axis=1), np.argmax(below, axis=1), M)
    out = [None] * k
    for r in range(k):
        if fall[r].any():
            i = int(np.argmax(fall[r]))
            out[r] = (ts[i], ts[i + 1], G[r, i], G[r, i + 1])
        elif first_below[r] < armed_at[r]:  # from about 0 downwards, never armed
            j = int(first_below[r])
            up = np.nonzero(pos[r, :j])[0]
            if up.size:
                i = int(up[-1])
                out[r] = (ts[i], ts[i + 1], G[r, i], G[r, i + 1])
            else:
                out[r] = (ts[0], ts[0], G[r, 0], G[r, 0])
    if M > 2:
        inner = G[:, 1:-1]
        i = np.argmin(inner, axis=1) + 1
        rows = np.arange(k)
        g0, g1, g2 = G[rows, i - 1], G[rows, i], G[rows, i + 1]
        curv = g0 - 2.0 * g1 + g2
        with np.errstate(divide="ignore", invalid="ignore"):
            vertex = g1 - (g2 - g0) ** 2 / (8.0 * curv)
        dip = (armed_at == 0) & pos[:, 1:].all(axis=1) & (g0 > 0.0) & (curv > 0.0) & \
            (vertex <= 0.0)
        for r in np.nonzero(dip)[0]:
            if out[r] is None:
                out[r] = ("dip", int(i[r]))
    return out, armed | above.any(axis=1)


def _dip(gv, ts, i: int, g_lo: float):
    """(lo, hi, g(lo), g(hi)) bracketing a dip of g to <= 0 about the interior sample i of
    the times ts [s] (its neighbours' interval sampled finely, twice, each time about the
    lowest sample; ``gv``: g on arrays of times), or None. g_lo: g at ts[i - 1]."""
    lo, hi = ts[i - 1], ts[i + 1]
    for _ in range(2):
        tf = np.linspace(lo, hi, _FINE)
        gf = gv(tf)
        low = np.nonzero(gf <= 0.0)[0]
        if low.size:
            k = int(low[0])
            return tf[k - 1], tf[k], gf[k - 1], gf[k]
        k = int(np.argmin(gf))
        lo, hi = tf[max(k - 1, 0)], tf[min(k + 1, _FINE - 1)]
    return None


class HERMITE_FLOATS:
    """The ``xp`` namespace of :func:`hermite_min` on floats (the driver's few functions)."""

    sqrt, copysign = math.sqrt, math.copysign
    minimum, maximum = min, max

    @staticmethod
    def ratio(a, b):
        """a / b, 0 where b = 0."""
        return a / b if b != 0.0 else 0.0

    @staticmethod
    def unit(u):
        """u clipped to [0, 1]."""
        return min(1.0, max(0.0, u))


class HERMITE_ARRAYS:
    """The ``xp`` namespace of :func:`hermite_min` on numpy arrays (the batch's runs)."""

    sqrt, copysign, minimum, maximum = np.sqrt, np.copysign, np.minimum, np.maximum

    @staticmethod
    def ratio(a, b):
        """a / b, 0 where b = 0."""
        return np.divide(a, b, out=np.zeros(np.broadcast(a, b).shape), where=b != 0.0)

    @staticmethod
    def unit(u):
        """u clipped to [0, 1]."""
        return np.clip(u, 0.0, 1.0)


def hermite_min(g0, g1, d0, d1, h, xp=HERMITE_ARRAYS):
    """The minimum over a step of length h [s] of the cubic with the values g0, g1 and the
    slopes d0, d1 [1/s] at its ends: the step's Hermite estimate of an event function's lowest
    value (floats with ``xp=HERMITE_FLOATS``, or numpy arrays of one shape, elementwise).

    The cubic p(u) = g0 + b1 u + b2 u^2 + b3 u^3 on u in [0, 1] takes its minimum at an end or
    at a root of p'(u) = b1 + 2 b2 u + 3 b3 u^2 (both roots by the stable quadratic formula;
    with no real root p is monotone and the points evaluated instead lie inside [0, 1])."""
    b1 = h * d0
    b2 = 3.0 * (g1 - g0) - h * (2.0 * d0 + d1)
    b3 = 2.0 * (g0 - g1) + h * (d0 + d1)
    A, B, C = 3.0 * b3, 2.0 * b2, b1
    q = -0.5 * (B + xp.copysign(xp.sqrt(xp.maximum(B * B - 4.0 * A * C, 0.0)), B))
    best = xp.minimum(g0, g1)
    for u in (xp.ratio(q, A), xp.ratio(C, q)):
        u = xp.unit(u)
        best = xp.minimum(best, g0 + u * (b1 + u * (b2 + u * b3)))
    return best


#: The largest |H10| = |H11| of the cubic Hermite basis on [0, 1] (at u = 1/3 and 2/3).
_H_MAX = 4.0 / 27.0


def hermite_lower_bound(low, h, d0, d1, xp=np):
    """A lower bound of the Hermite cubic through a step's end values (the lower one ``low``)
    with slopes d0, d1 [1/s] over the step h [s] (numpy arrays, or floats with
    ``xp=HERMITE_FLOATS``): low - 4/27 h (max(-d0, 0) + max(d1, 0)) (:func:`_needs_scan`);
    where it stays at or above half of ``low`` the cubic cannot dip there."""
    return low - _H_MAX * h * (xp.maximum(-d0, 0.0) + xp.maximum(d1, 0.0))


def _needs_scan(a, b, da, db, h: float) -> bool:
    """Whether the scan of a step is needed: a component whose values at the step's ends
    (a, b, lists of floats) are both > 0 and whose Hermite cubic (slopes da, db, step h [s])
    dips below half of the lower end value; always when the slopes at the start are unknown
    (da None).

    The cubic g0 H00 + g1 H01 + h d0 H10 + h d1 H11 is at least
    min(g0, g1) - 4/27 h (max(-d0, 0) + max(d1, 0)) (H00 + H01 = 1, both >= 0;
    0 <= H10 = u (1 - u)^2 <= 4/27; -4/27 <= H11 = -u^2 (1 - u) <= 0): where that bound stays
    above half the lower end value the minimum is not computed."""
    if da is None:
        return True
    for g0, g1, d0, d1 in zip(a, b, da, db):
        if g0 > 0.0 and g1 > 0.0:
            low = g0 if g0 < g1 else g1
            if hermite_lower_bound(low, h, d0, d1, HERMITE_FLOATS) >= 0.5 * low:
                continue
            if hermite_min(g0, g1, d0, d1, h, HERMITE_FLOATS) < 0.5 * low:
                return True
    return False


def _floats(values) -> list:
    """An event group's values as a list of floats (a list is taken as it is)."""
    if type(values) is list:
        return values
    return values.tolist() if type(values) is np.ndarray else [float(v) for v in values]


def _first_event(groups, g0, d0, armed, t0: float, t1: float, y1, dense, floors_of):
    """The first event crossing in the step [t0, t1] [s] as (Event, t_event [s]), or None;
    and the groups' values, slopes and armed flags at t1 (the next step's start).

    groups: the EventFunction groups; g0, d0, armed: their values, slopes [1/s] (None where
    unknown) and armed flags (see :func:`_brackets`) at t0, per group a list; y1: the state
    at t1; dense: the step's interpolant; floors_of: per group its noise floors, scaled
    (:func:`_noise`), a list. Each group is evaluated at t1; a scannable group also just
    before t1 (its slope there, by a backward difference on the interpolant) and, where a
    crossing may be bracketed or its Hermite cubic over the step dips (``_needs_scan``), on
    ``SCAN_POINTS`` interior points of the step. The step's test runs on Python floats (a
    few components); the scans on arrays."""
    g1, d1, armed1, best = [], [], [], None
    h = t1 - t0
    for gr, a, da, on, fl in zip(groups, g0, d0, armed, floors_of):
        b = _floats(gr.value(t1, y1))
        g1.append(b)
        maybe = False
        for x, p, q, f in zip(on, a, b, fl):
            if q <= 0.0 and ((x and p > 0.0) or (not x and q < -f)):
                maybe = True
                break
        if gr.values is None:
            d1.append(None)
            if not maybe:  # checked at the step's ends only: no crossing
                armed1.append(on if all(on) else [x or q > f for x, q, f in zip(on, b, fl)])
                continue
            ts, G = np.array([t0, t1]), np.array([a, b]).T
        else:
            delta = _SLOPE_STEP * h
            before = _floats(gr.value(t1 - delta, dense(t1 - delta)))
            db = [(q - r) / delta for q, r in zip(b, before)]
            d1.append(db)
            if not (maybe or _needs_scan(a, b, da, db, h)):
                armed1.append(on if all(on) else [x or q > f for x, q, f in zip(on, b, fl)])
                continue
            tin = t0 + h * _NODES
            V = np.asarray(gr.values(tin, np.array(dense(tin), dtype=float).reshape(-1, tin.size)),
                           dtype=float)
            ts, G = np.concatenate([[t0], tin, [t1]]), np.column_stack([a, V, b])
        brackets, now = _brackets(ts, G, np.array(on), np.array(fl))
        armed1.append(now.tolist())
        for j, bracket in enumerate(brackets):
            if bracket is None:
                continue

            def g(tau, gr=gr, j=j):
                return float(gr.value(tau, dense(tau))[j])
            if bracket[0] == "dip":
                def gv(tf, gr=gr, j=j):
                    return np.asarray(gr.values(tf, dense(tf)), dtype=float)[j]
                bracket = _dip(gv, ts, bracket[1], G[j, bracket[1] - 1])
                if bracket is None:
                    continue
            if best is not None and bracket[0] >= best[1]:
                continue
            te = _root(g, *bracket)
            if best is None or te < best[1]:
                best = (gr.events[j], te)
    return best, g1, d1, armed1


def _states_at(denses, ts):
    """The states (n, K) at the times ts (K,) [s], each from its step's interpolant in
    ``denses``: the :class:`Nordsieck` ones all at once (their histories, gathered by order,
    padded with zeros to the highest; the sum in another order than the step's own call, so
    the last bits may differ: for the slopes only), others one by one."""
    if not all(type(dn) is Nordsieck for dn in denses):
        return np.column_stack([dn(t) for dn, t in zip(denses, ts.tolist())])
    by_order: dict = {}
    for i, dn in enumerate(denses):
        by_order.setdefault(dn.p.size, []).append(i)
    p = max(by_order)
    YH = np.zeros((len(denses), denses[0].yh.shape[0], p))
    for size, idx in by_order.items():  # the histories of one order in one copy
        YH[idx, :, :size] = [denses[i].yh for i in idx]
    u = (ts - np.array([dn.t for dn in denses])) / np.array([dn.h for dn in denses])
    W = np.empty((p, u.size))  # the powers u^0 .. u^(p - 1)
    W[0] = 1.0
    for j in range(1, p):
        W[j] = W[j - 1] * u
    return ((YH * W.T[:, None, :]).reshape(-1, p) @ np.ones(p)).reshape(u.size, -1).T


def _nordsieck_at(denses, T):
    """The states (B, n, m) of B :class:`Nordsieck` interpolants of one order and state size
    at their times T (B, m) [s], in one stacked product: numpy's stacked matmul multiplies
    each step's matrices as ``np.dot`` does and the powers are taken elementwise as in
    :meth:`Nordsieck.__call__`, so that each state has the bits of the step's own call."""
    t1 = np.array([dn.t for dn in denses])[:, None]
    U = (T - t1) / np.array([dn.h for dn in denses])[:, None]
    return np.matmul(np.stack([dn.yh for dn in denses]), U[:, None, :] ** denses[0].p[:, None])


def _batch_values(groups, t0: float, taken):
    """The event groups' values G (k, K) at the ends of a batch of K steps (``taken``: their
    (t1 [s], state, interpolant)) and, for a scannable group, their slopes D (k, K) [1/s]
    there by the same backward difference on each step's interpolant as
    :func:`_first_event` (None for a group without ``values``): per group lists. Each group
    is evaluated on arrays over the batch (``values``, at the ends and the backward
    differences' points in one call; or, from ``ENDS_MIN`` steps on, ``ends`` for one
    checked at the step ends only: the servo margin, at every end), else step by step."""
    T1 = np.array([t for t, _, _ in taken])
    Y1 = np.array([y for _, y, _ in taken]).T
    G1, D1 = [], []
    K, delta = T1.size, None
    for gr in groups:
        k = len(gr.events)
        slopes = None
        if gr.values is not None:  # at the ends and just before them, in one call
            if delta is None:  # the slopes' points
                delta = _SLOPE_STEP * np.diff(np.concatenate([[t0], T1]))
                TB = T1 - delta
                YB = _states_at([dense for _, _, dense in taken], TB)
            GG = np.asarray(gr.values(np.concatenate([T1, TB]), np.hstack([Y1, YB])),
                            dtype=float).reshape(k, -1)
            G = GG[:, :K]
            slopes = (G - GG[:, K:]) / delta
        elif gr.ends is not None and K >= ENDS_MIN:
            G = np.asarray(gr.ends(T1, Y1), dtype=float).reshape(k, -1)
        else:
            G = np.array([_floats(gr.value(t, y)) for t, y, _ in taken], dtype=float).T
        G1.append(G)
        D1.append(slopes)
    return T1, G1, D1


def _quiet_steps(g0, d0, armed, t0: float, T1, G1, D1, floors):
    """The number of steps of a batch (the first starts at t0 [s]) before the first one that
    :func:`_first_event` must look at (a crossing may be bracketed at its ends, or a scannable
    group's Hermite cubic dips: its tests, on arrays over the steps), and per group the armed
    flags (k, K) after each step (valid for those quiet steps).

    g0, d0, armed: per group the values, slopes (None where unknown) and armed flags at t0
    (lists); T1 (K,): the steps' ends [s]; G1, D1: per group the values (k, K) and the slopes
    (k, K) (None for a group without ``values``) there (:func:`_batch_values`); floors: per
    group the noise floors (k,)."""
    K = T1.size
    busy = np.zeros(K, dtype=bool)
    armed_after = []
    H = None
    for a, da, on, fl, G, D in zip(g0, d0, armed, floors, G1, D1):
        G0 = np.column_stack([a, G[:, :-1]])
        f = np.asarray(fl)[:, None]
        on = np.array(on, dtype=bool)[:, None]
        after = np.logical_or.accumulate(G > f, axis=1) | on
        before = np.column_stack([on, after[:, :-1]])
        busy |= ((G <= 0.0) & ((before & (G0 > 0.0)) | (~before & (G < -f)))).any(axis=0)
        armed_after.append(after)
        if D is None:
            continue
        if da is None:  # no slope at the segment's start: the first step is scanned
            busy[0] = True
            da = D[:, 0]
        D0 = np.column_stack([da, D[:, :-1]])
        if H is None:
            H = np.diff(np.concatenate([[t0], T1]))
        low = np.minimum(G0, G)
        maybe = (G0 > 0.0) & (G > 0.0) & ~(hermite_lower_bound(low, H, D0, D) >= 0.5 * low)
        if maybe.any():
            Hb = np.broadcast_to(H, G.shape)
            dips = np.zeros_like(maybe)
            dips[maybe] = hermite_min(G0[maybe], G[maybe], D0[maybe], D[maybe],
                                      Hb[maybe]) < 0.5 * low[maybe]
            busy |= dips.any(axis=0)
    return (int(np.argmax(busy)) if busy.any() else K), armed_after


def _batch_size(size: int, T1, G1, D1, h: float) -> int:
    """The number of steps of the next batch: twice this one's ``size`` at most, and at most
    half the steps (of the last one, h [s]) after which a component would reach 0 on the
    parabola through its value, its slope and the change of its slope over the batch (a
    group without slopes: the change of its value over the batch's last two steps); at least
    1, at most ``BATCH``. The batch only changes the cost: the steps past an event are
    discarded."""
    n = min(2 * size, BATCH)
    if h <= 0.0:
        return 1
    span = float(T1[-1] - T1[0])
    for G, D in zip(G1, D1):
        g = G[:, -1].tolist()
        if D is not None:
            rate = D[:, -1].tolist()
            curv = ((D[:, -1] - D[:, 0]) / span).tolist() if span > 0.0 else [0.0] * len(g)
        elif G.shape[1] > 1:
            dt = float(T1[-1] - T1[-2])
            rate = [(a - b) / dt for a, b in zip(g, G[:, -2].tolist())]
            curv = [0.0] * len(g)
        else:
            continue
        for gi, di, ai in zip(g, rate, curv):
            tau = _time_to_zero(gi, di, ai) if gi > 0.0 else math.inf
            if 0.5 * tau < n * h:
                n = int(0.5 * tau / h)
    return max(1, n)


def _time_to_zero(g: float, d: float, a: float) -> float:
    """The first time tau > 0 [s] where g + d tau + a tau^2 / 2 reaches 0 (g > 0, slope d,
    curvature a), or inf where it never does."""
    never = math.inf
    if a == 0.0:
        return g / -d if d < 0.0 else never
    disc = d * d - 2.0 * a * g
    if not disc >= 0.0:
        return never
    r = math.sqrt(disc)
    roots = [x for x in ((-d - r) / a, (-d + r) / a) if x > 0.0]
    return min(roots) if roots else never


def _ends_of(j: int, j0: int, G1, D1, armed_after) -> tuple:
    """(values, slopes, armed flags) per group, as lists, at the end of the quiet step j of a
    batch (``armed_after`` counted from its step j0)."""
    return ([G[:, j].tolist() for G in G1],
            [None if D is None else D[:, j].tolist() for D in D1],
            [A[:, j - j0].tolist() for A in armed_after])


def _segment(prob, run: _Samples, stepper, t0: float, s0, mode, k: int, rtol, atol,
             retry: float | None):
    """Integrate one mode from (t0, s0) sampling from grid index k, up to the end of the run
    or, when ``retry`` is a time [s] (the re-integration after a failed step), up to it.
    Returns ("finished", k, t, s, steps), ("event", event, t, s, k, steps),
    ("stop", status, message, stop time, steps) or ("retry", t, s, k, horizon, steps).

    The steps are taken in batches (:func:`_batch_size`) whose event functions are evaluated
    together, on arrays (:func:`_batch_values`); the steps where no crossing can lie
    (:func:`_quiet_steps`) need no more, and each other one is looked at by
    :func:`_first_event` in turn. The steps of a batch past an event are discarded: the run
    restarts from the located point (the results are those of a check after every step)."""
    grid = run.grid
    t_end = float(grid[-1]) if retry is None else min(float(grid[-1]), retry)
    evs = prob.events(mode)
    faults = (ReachError, SingularityError) + tuple(prob.faults)
    steps = 0

    fun = functools.partial(prob.rhs, mode=mode)
    atols = np.concatenate([atol, np.full(s0.size - atol.size, atol[0])])
    name = stepper.__name__
    t_prev, s_prev = t0, np.array(s0, dtype=float)
    try:
        g0 = [_floats(gr.value(t0, s0)) for gr in evs]
        floors_of = [(_noise(rtol, atol) * gr.floor_values()).tolist() for gr in evs]
        armed = [[x > f for x, f in zip(g, fl)] for g, fl in zip(g0, floors_of)]
        solver = stepper(fun, t0, s0, t_end, rtol=rtol, atol=atols)
    except faults as exc:  # the right-hand side fails at the segment's start
        return ("stop", *prob.stop_reason(exc, t0), steps)
    d0 = [None] * len(evs)
    h_last, size = 0.0, 1
    while True:
        failure, taken = None, []
        while len(taken) < size:
            try:
                msg = solver.step()
                if solver.status == "failed":
                    failure = msg
            except faults as exc:
                failure = exc
            if failure is not None:
                break
            taken.append((solver.t, solver.y, solver.dense_output()))
            if solver.status == "finished":
                break
        T1 = G1 = D1 = None
        if evs and taken:
            try:
                T1, G1, D1 = _batch_values(evs, t_prev, taken)
            except faults:  # an event function off the workspace: step by step below
                T1 = None
        quiet, j0 = 0, 0  # steps from j0 on are quiet up to quiet
        if T1 is not None:
            quiet, armed_after = _quiet_steps(g0, d0, armed, t_prev, T1, G1, D1, floors_of)
        last = None  # the last quiet step whose end values are not yet taken as the start's
        j = 0
        while j < len(taken):
            if j < quiet:  # no crossing in steps j .. quiet - 1: their ends' values suffice
                e, k = run.upto_steps(k, T1, taken, j, quiet, mode)
                steps += e - j
                last = e - 1
                t1, y1, _ = taken[last]
                h_last = t1 - (taken[last - 1][0] if last > j else t_prev)
                t_prev, s_prev = t1, y1
                if k >= grid.size:
                    return ("finished", k, t_prev, s_prev.copy(), steps)
                j = e
                continue
            t1, y1, dense = taken[j]
            steps += 1
            if last is not None:
                g0, d0, armed = _ends_of(last, j0, G1, D1, armed_after)
                last = None
            try:
                hit, g0, d0, armed = _first_event(evs, g0, d0, armed, t_prev, t1, y1,
                                                  dense, floors_of)
            except faults as exc:  # an event function off the workspace: too far
                if retry is None:
                    return ("retry", t_prev, s_prev.copy(), k,
                            _horizon(t_prev, h_last, grid), steps)
                return ("stop", *prob.stop_reason(exc, t_prev), steps)
            if hit is not None:
                ev, te = hit
                k = run.upto(k, te, dense, mode)
                return ("event", ev, te, np.asarray(dense(te), dtype=float), k, steps)
            if T1 is not None and j + 1 < len(taken):  # the rest from this step's end
                j0 = j + 1
                n, armed_after = _quiet_steps(g0, d0, armed, t1, T1[j0:],
                                              [G[:, j0:] for G in G1],
                                              [None if D is None else D[:, j0:]
                                               for D in D1], floors_of)
                quiet = j0 + n
            k = run.upto(k, t1, dense, mode)
            h_last = t1 - t_prev
            t_prev, s_prev = t1, y1
            if k >= grid.size:
                return ("finished", k, t_prev, s_prev.copy(), steps)
            j += 1
        if last is not None:
            g0, d0, armed = _ends_of(last, j0, G1, D1, armed_after)
        if failure is not None:
            if retry is None:
                return ("retry", t_prev, s_prev.copy(), k, _horizon(t_prev, h_last, grid),
                        steps)
            if isinstance(failure, Exception):
                return ("stop", *prob.stop_reason(failure, t_prev), steps)
            return ("stop", *prob.failure_reason(solver.t, solver.y, failure, name), steps)
        if solver.status == "finished":
            return ("finished", k, t_prev, s_prev.copy(), steps)
        size = 1 if T1 is None else _batch_size(size, T1, G1, D1, h_last)


def _noise(rtol: float, atol) -> float:
    """The factor of the event functions' noise floors (set for rtol 1e-9 and atol 1e-12,
    pinmm's defaults): the interpolant's error, and with it the noise of an event function
    about 0, grows with the tolerances."""
    return max(1.0, rtol / 1e-9, float(np.max(atol)) / 1e-12)


def _horizon(t: float, h_last: float, grid) -> float:
    """The end [s] of the re-integration after a step failed from t [s]: ten of the last
    accepted steps h_last [s] (one sampling interval where no step was accepted yet)."""
    return t + 10.0 * (h_last if h_last > 0.0 else float(grid[1] - grid[0]))


def integrate(prob, s0, grid: np.ndarray, integrator: str = "LSODA", rtol: float = 1e-9,
              atol=1e-12, progress=None) -> Trajectory:
    """Integrate the formulation ``prob`` from s0 at grid[0] = 0, sampling at ``grid`` [s].

    Args:
        prob: a :class:`pinmm.formulations.base.Formulation` (servo or forward).
        s0: initial state (n_base,) in the formulation's layout.
        grid: sampling times [s], increasing, from 0; the run ends at grid[-1].
        integrator: a key of ``INTEGRATORS``.
        rtol, atol: tolerances (atol a scalar or an (n_base,) vector; an airborne wheel's
            height gets atol[0] [m]).
        progress: an object with ``update(n)`` (e.g. a tqdm bar), or None.

    Returns:
        A :class:`Trajectory`.
    """
    mode, s, initial = prob.start(np.asarray(s0, dtype=float))
    events = [e for e in initial if e[2] not in _SWITCHES]
    switches = [e for e in initial if e[2] in _SWITCHES]
    atol = np.broadcast_to(np.asarray(atol, dtype=float), (prob.n_base,)).copy()
    run = _Samples(prob, grid, s, mode, progress)
    stepper = INTEGRATORS[integrator]
    t, k, retry, steps, stalled = 0.0, 1, None, 0, 0
    status = message = stop_time = margin = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        while k < grid.size:
            tight = retry is not None
            end = _segment(prob, run, DOP853 if tight else stepper, t, s, mode, k,
                           _RETRY_RTOL if tight else rtol,
                           np.minimum(atol, _RETRY_ATOL) if tight else atol, retry)
            steps += end[-1]
            if end[0] == "finished":
                _, k, t, s, _ = end
                if tight:  # past the failure without an event: back to the user's stepper
                    retry = None
                    continue
                break
            if end[0] == "retry":
                _, t, s, k, retry, _ = end
                continue
            if end[0] == "stop":
                _, status, message, stop_time, _ = end
                break
            _, ev, te, se, k, _ = end
            if ev.action == "stop":
                status, message, stop_time, margin = prob.stop_event(mode, ev, te, se)
                break
            stalled = stalled + 1 if te - t <= _STALL * max(1.0, abs(te)) else 0
            if stalled >= MAX_STALLED_EVENTS:  # switches that make no progress: chattering
                status = "integrator failed"
                message = (f"the events chatter at t = {te:.9g} s: {stalled} switches in a row "
                           f"(the last a {ev.kind} of {_what(ev)}) less than {_STALL:g} s "
                           "apart; the mode cannot settle there")
                break
            (switches if ev.kind in _SWITCHES else events).append(
                (float(te), ev.index, ev.kind))
            mode, s = prob.switch(mode, ev, te, se)
            t, retry = float(te), None
    if status is None:
        status, message = "finished", ""
    traj = run.trajectory(status, message, stop_time, margin, events, switches, steps)
    if caught:  # never a third-party warning as the only explanation: it goes in the message
        said = "; ".join(sorted({str(w.message).strip() for w in caught}))
        traj.message = (traj.message + "; " if traj.message else "") + f"scipy warned: {said}"
    return traj
