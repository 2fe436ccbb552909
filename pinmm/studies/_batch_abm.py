"""A vectorised fixed-step Adams-Bashforth-Moulton integrator (PECE) for many runs at once.

Order ``k`` (default 10): the predictor is the k-step Adams-Bashforth formula (order k), the
corrector the Adams-Moulton formula on the same k past derivatives and the predicted one (order
k + 1), each followed by an evaluation (PECE: two right-hand-side evaluations per step). The
step h = dt / m divides the sampling interval, so every m-th step lands on a sample: no
interpolation, and the evaluation after the corrector is the sample's full output. The first
k - 1 steps come from the batched DOP853 (:mod:`pinmm.studies._batch_dop853`) at tight
tolerances.

Error guard: the predictor-corrector difference |y_C - y_P| estimates the local error of each
step. A run whose difference exceeds ``guard`` times its state's running amplitude (plus a
floor) leaves the batch (flagged), so that no run keeps an estimate beyond the stated bound;
an instability (a mode outside the stability region) shows there first.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np

from ..integrate import hermite_min
from ..integrate.driver import hermite_lower_bound
from ._batch_dop853 import integrate_batch

__all__ = ["adams_coefficients", "integrate_abm", "ORDER", "stable_step"]

#: Default order of the Adams-Bashforth predictor.
ORDER = 10
#: Tolerances of the DOP853 start-up steps.
_START_RTOL, _START_ATOL = 1e-12, 1e-15


def adams_coefficients(nodes) -> np.ndarray:
    """Weights b_j with integral_0^1 p(s) ds = sum_j b_j p(s_j) for every polynomial p of
    degree < len(nodes) (the nodes s_j in units of the step, t_n at 0), computed exactly in
    rationals."""
    s = [Fraction(n) for n in nodes]
    K = len(s)
    M = [[sj ** p for sj in s] + [Fraction(1, p + 1)] for p in range(K)]
    for c in range(K):
        piv = next(r for r in range(c, K) if M[r][c] != 0)
        M[c], M[piv] = M[piv], M[c]
        for r in range(K):
            if r != c and M[r][c] != 0:
                f = M[r][c] / M[c][c]
                M[r] = [a - f * b for a, b in zip(M[r], M[c])]
    return np.array([float(M[i][K] / M[i][i]) for i in range(K)])


@lru_cache(maxsize=None)
def _weights(order: int) -> tuple[np.ndarray, np.ndarray]:
    """(predictor, corrector) weights of the PECE pair of this order."""
    return (adams_coefficients([-j for j in range(order)]),
            adams_coefficients([1] + [-j for j in range(order)]))


def _amplification(z: complex, order: int) -> float:
    """Spectral radius of one PECE step on y' = lambda y at z = h lambda."""
    k = order
    bP, bC = _weights(k)
    n = k + 1
    E = np.eye(n, dtype=complex)  # state (y_n, f_n, ..., f_{n-k+1})
    yP = E[0] + sum(b * E[1 + j] for j, b in enumerate(bP))
    yC = E[0] + bC[0] * z * yP + sum(b * E[1 + j] for j, b in enumerate(bC[1:]))
    A = np.zeros((n, n), dtype=complex)
    A[0], A[1] = yC, z * yC
    A[2:] = E[1:k]
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def stable_step(lams, order: int = ORDER, h_max: float = 1.0) -> float:
    """The largest h <= h_max [s] (to 0.1 %) with h lambda in the method's stability region
    for every eigenvalue ``lams`` [1/s] (bisection on the PECE step's spectral radius)."""
    lams = [complex(x) for x in lams if abs(x) > 0]
    if not lams:
        return h_max

    def ok(h):
        return all(_amplification(h * x, order) <= 1.0 + 1e-12 for x in lams)

    lo, hi = 0.0, h_max
    if ok(hi):
        return hi
    while hi - lo > 1e-3 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def integrate_abm(fun, full, y0: np.ndarray, grid: np.ndarray, m, order: int = ORDER,
                  guard: float = 1e-5, amp_floor: float = 1e-4, guarded: int = 4):
    """Integrate R runs from y0 (R, n) at t = 0 on the sampling grid (G,) (uniform spacing
    dt, grid[0] = 0) with the step dt / m, m one count for every run or one per run.

    Args:
        fun: ``fun(t, y, ids) -> (dy, bad)`` (see :func:`integrate_batch`), or ``(dy, bad,
            watched)`` with watched (len(ids), 2 k): k event functions (the wheel loads [N])
            and their rates [1/s]; a run whose function's Hermite cubic over a step
            (:func:`pinmm.integrate.hermite_min`) dips to <= 0, or to below half its lower end
            value (a dip the step may not resolve), leaves the batch. ``t`` (len(ids),) holds
            each run's own time [s].
        full: ``full(t, y, ids) -> (dy, bad, extra)``, extra a dict of (len(ids), ...) arrays
            (the outputs at a sample); its ``dy`` and ``bad`` must be those of ``fun`` (it is
            called for every run of a step on which one of them lands on a sample).
        m: steps per sampling interval (>= 1): an int, or one per run (R,). The runs of one
            m take their start-up together (:func:`integrate_batch`), then every run takes
            its own steps of dt / m in lockstep with the others, one step each per
            iteration, so that each run's arithmetic is that of a batch of its m alone (the
            runs with fewer steps finish first).
        order: the predictor's order k.
        guard, amp_floor: a run leaves when |y_C - y_P| > guard * (running max |y| +
            amp_floor) on one of the first ``guarded`` state components.

    Returns:
        (Y (R, G, n), extras {name: (R, G, ...)} (views of sample-major arrays; the values
        of a run that left are undefined), left (R,) bool, nfev (R,), est (R,) the
        largest predictor-corrector difference relative to the guard's bound).
    """
    y0 = np.asarray(y0, dtype=float)
    R, n = y0.shape
    G = grid.size
    dt = float(grid[1] - grid[0])
    ms = np.broadcast_to(np.asarray(m, dtype=np.int64), (R,))
    k = order
    bP, bC = _weights(k)
    # sample-major storage (one contiguous row of runs per sample)
    Yg = np.full((G, R, n), np.nan)
    extras: dict = {}
    left = np.zeros(R, dtype=bool)
    nfev = np.zeros(R, dtype=np.int64)
    est = np.zeros(R)

    def store(g, y, ids, ds_extra, rows=None):
        """Keep the states y and the outputs of ``ds_extra`` of the runs ``ids`` at their
        samples g (the rows ``rows`` of them only, when given); returns the flags."""
        _, bad, extra = ds_extra
        Yg[g, ids if rows is None else ids[rows]] = y if rows is None else y[rows]
        for name, val in extra.items():
            if name == "watched":
                continue
            if name not in extras:
                extras[name] = np.empty((G, R) + val.shape[1:])
            extras[name][g, ids if rows is None else ids[rows]] = \
                val if rows is None else val[rows]
        return bad

    # start-up, per step count: the first k - 1 steps by DOP853 on that fine grid
    parts = []  # per step count: (ids, h, last fine step, y, hist, w_prev, amp)
    for mv in np.unique(ms):
        mv = int(mv)
        h = dt / mv
        nfine = (G - 1) * mv
        runs = np.flatnonzero(ms == mv)
        nstart = min(k, nfine + 1)
        fine_start = np.arange(nstart) * h
        if nstart > 1:
            start = integrate_batch(lambda t, y, ids, runs=runs: fun(t, y, runs[ids])[:2],
                                    y0[runs], fine_start, _START_RTOL, _START_ATOL, h)
            left[runs] |= start.left
            nfev[runs] += start.nfev
            Ys = start.Y
        else:
            Ys = y0[runs][:, None, :]
        loc = np.nonzero(~left[runs])[0]  # rows of Ys
        hist = []
        w_prev = None
        for j in range(nstart):
            ids = runs[loc]
            t = np.full(ids.size, j * h)
            y = Ys[loc, j]
            if j % mv == 0:
                r = full(t, y, ids)
                bad = store(j // mv, y, ids, r)
                f, w = r[0], r[2].get("watched")
            else:
                out = fun(t, y, ids)
                f, bad, w = out[0], out[1], _watched(out)
            if w_prev is not None:
                bad = bad | _dips(w_prev, w, h)
            w_prev = w
            nfev[ids] += 1
            left[ids[bad]] = True
            hist.insert(0, f)
        keep = ~left[runs[loc]]
        loc = loc[keep]
        if nstart < k or not loc.size:  # fewer steps than the order: the grid ended in the start-up
            continue
        parts.append((runs[loc], np.full(loc.size, h), np.full(loc.size, nfine),
                      Ys[loc, nstart - 1].copy(), [f[keep] for f in hist],
                      None if w_prev is None else w_prev[keep],
                      np.max(np.abs(Ys[loc, :nstart, :guarded]), axis=1)))
    if not parts:
        return _by_run(Yg, extras, left, nfev, est)
    ids = np.concatenate([p[0] for p in parts])
    hs = np.concatenate([p[1] for p in parts])
    last = np.concatenate([p[2] for p in parts])
    y = np.concatenate([p[3] for p in parts])
    hist = [np.concatenate([p[4][i] for p in parts]) for i in range(k)]
    w_prev = None if any(p[5] is None for p in parts) else \
        np.concatenate([p[5] for p in parts])
    amp = np.concatenate([p[6] for p in parts])
    mi = ms[ids]
    hc = hs[:, None]
    for j in range(k - 1, int(last.max())):
        done = last <= j  # these runs have reached their last sample
        if done.any():
            ids, y, amp, hs, hc, last, mi, w_prev, *hist = _rows(
                ~done, ids, y, amp, hs, hc, last, mi, w_prev, *hist)
        if not ids.size:
            break
        t1 = (j + 1) * hs
        H = np.asarray(hist).reshape(k, -1)  # the k past derivatives, one row each
        yP = y + hc * np.dot(bP[None], H).reshape(y.shape)  # np.tensordot(bP, hist, 1)
        fP, bad = fun(t1, yP, ids)[:2]
        yC = y + hc * (bC[0] * fP + np.dot(bC[None, 1:], H).reshape(y.shape))
        at = (j + 1) % mi == 0  # the runs whose step lands on a sample
        if at.any():
            r = full(t1, yC, ids)
            every = bool(at.all())
            bad |= store((j + 1) // mi if every else (j + 1) // mi[at], yC, ids, r,
                         None if every else at)
            fC, wC = r[0], r[2].get("watched")
        else:
            out = fun(t1, yC, ids)
            fC, wC = out[0], _watched(out)
            bad |= out[1]
        if w_prev is not None:
            bad |= _dips(w_prev, wC, hc)
        w_prev = wC
        nfev[ids] += 2
        amp = np.maximum(amp, np.abs(yC[:, :guarded]))
        ratio = np.max(np.abs(yC - yP)[:, :guarded] / (guard * (amp + amp_floor)), axis=1)
        est[ids] = np.maximum(est[ids], ratio)
        bad |= ~(ratio <= 1.0)
        y = yC
        hist = [fC] + hist[:-1]
        if bad.any():
            left[ids[bad]] = True
            ids, y, amp, hs, hc, last, mi, w_prev, *hist = _rows(
                ~bad, ids, y, amp, hs, hc, last, mi, w_prev, *hist)
    return _by_run(Yg, extras, left, nfev, est)


def _rows(keep, *arrays) -> list:
    """The rows ``keep`` (a bool mask over the batch's runs) of each of ``arrays`` (None
    stays None)."""
    return [None if a is None else a[keep] for a in arrays]


def _watched(out):
    """The watched event functions and rates of a right-hand side's answer, or None."""
    return out[2] if len(out) > 2 else None


def _dips(wa, wb, h) -> np.ndarray:
    """(m,) bool: the runs whose watched functions (values and rates wa, wb (m, 2 k) at the
    ends of a step of h [s], a float or one per run (m, 1)) dip inside it to <= 0 or below
    half their lower end value."""
    if wa is None or wb is None:
        return np.zeros((wa if wb is None else wb).shape[0], dtype=bool)
    k = wa.shape[1] // 2
    a, b, da, db = wa[:, :k], wb[:, :k], wa[:, k:], wb[:, k:]
    # the cubic's lower bound of pinmm.integrate.driver's scan test: where it stays above half
    # the lower end value (both ends > 0) the cubic cannot dip, its minimum is not computed
    low = np.minimum(a, b)
    safe = (low > 0.0) & (hermite_lower_bound(low, h, da, db) >= 0.5 * low)
    out = np.zeros(wa.shape[0], dtype=bool)
    rows = ~safe.all(axis=1)
    if rows.any():
        a, b, low = a[rows], b[rows], low[rows]
        cubic = hermite_min(a, b, da[rows], db[rows], h if np.ndim(h) == 0 else h[rows])
        out[rows] = np.any((cubic <= 0.0) | (cubic < 0.5 * low), axis=1)
    return out


def _by_run(Yg, extras, left, nfev, est):
    """Run-major views (R, G, ...) of the sample-major arrays."""
    Y = np.swapaxes(Yg, 0, 1)
    return Y, {k: np.swapaxes(v, 0, 1) for k, v in extras.items()}, left, nfev, est
