"""A vectorised Dormand-Prince 8(5,3) integrator (DOP853) for many runs at once.

Every run keeps its own time, step size and error control: the algorithm applied to each run is
exactly scipy's ``DOP853`` (same coefficients, the same error norm, step-size rule, initial-step
selection and 7th-order dense output), so a batched run takes the step sequence the single
scipy stepper would take. The runs are integrated in lockstep (one vectorised right-hand-side
call per stage for all active runs); a run leaves the batch when it reaches the end of the
sampling grid, or when the right-hand side flags it (an event the batch does not handle), or
when its step size collapses.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import DOP853 as _SCIPY_DOP853

__all__ = ["BatchTrajectory", "integrate_batch", "tableau"]


def tableau() -> tuple:
    """(A (16, 16), B (12,), C (16,), E3 (13,), E5 (13,), D (4, 16)): the Dormand-Prince
    8(5,3) tableau with the three extra stages of its dense output, assembled from the
    attributes of scipy's public ``scipy.integrate.DOP853`` class (stages 0-11, the step's
    last evaluation f(t + h, y_new) as stage 12, then the extra stages 13-15), so that
    pinmm does not import scipy's private coefficient module."""
    d = _SCIPY_DOP853
    ns = d.n_stages  # 12
    nx = ns + 1 + d.A_EXTRA.shape[0]  # 16
    A = np.zeros((nx, nx))
    A[:ns, :ns] = d.A
    A[ns, :ns] = d.B
    A[ns + 1:] = d.A_EXTRA
    C = np.zeros(nx)
    C[:ns] = d.C
    C[ns] = 1.0
    C[ns + 1:] = d.C_EXTRA
    return A, np.array(d.B), C, np.array(d.E3), np.array(d.E5), np.array(d.D)


_A, _B, _C, _E3, _E5, _D = tableau()
_NS = _SCIPY_DOP853.n_stages  # 12
_NX = _A.shape[0]  # 16
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_EXPONENT = -1.0 / 8.0  # error estimator of order 7


class BatchTrajectory:
    """The samples of a batched integration.

    Attributes: ``Y`` (R, G, n) the states at the sampling grid (nan where a run did not get);
    ``done`` (R,) bool, the run reached the end of the grid; ``left`` (R,) bool, the run left
    the batch (flagged by the right-hand side or a collapsed step); ``nfev`` (R,) right-hand
    side evaluations per run; ``nsteps`` (R,) accepted steps; ``nrejected`` (R,) rejected
    steps."""

    def __init__(self, R: int, G: int, n: int):
        self.Y = np.full((R, G, n), np.nan)
        self.done = np.zeros(R, dtype=bool)
        self.left = np.zeros(R, dtype=bool)
        self.nfev = np.zeros(R, dtype=np.int64)
        self.nsteps = np.zeros(R, dtype=np.int64)
        self.nrejected = np.zeros(R, dtype=np.int64)


def _rms(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(a * a, axis=1))


def integrate_batch(fun, y0: np.ndarray, grid: np.ndarray, rtol: float, atol,
                    max_step: float = np.inf) -> BatchTrajectory:
    """Integrate R runs from y0 (R, n) at t = grid[0] = 0 to grid[-1], sampling at ``grid``.

    Args:
        fun: ``fun(t, y, ids) -> (dy, bad)`` for the runs ``ids`` (int array) at their times
            t (m,) [s] and states y (m, n): derivatives (m, n) and a bool (m,) mask of runs
            that must leave the batch (their values are ignored).
        y0: initial states (R, n).
        grid: sampling times (G,) [s], increasing, grid[0] = 0.
        rtol: relative tolerance; atol: absolute tolerance (scalar or (n,)).
        max_step: the largest step [s] (scipy's ``max_step``).
    """
    y0 = np.asarray(y0, dtype=float)
    R, n = y0.shape
    G = grid.size
    T = float(grid[-1])
    atol = np.broadcast_to(np.asarray(atol, dtype=float), (n,))
    out = BatchTrajectory(R, G, n)
    out.Y[:, 0] = y0
    ids = np.arange(R)
    t = np.zeros(R)
    y = y0.copy()
    f, bad = fun(t, y, ids)
    out.nfev[ids] += 1
    # initial step (scipy's select_initial_step, order 7), per run
    scale = atol + np.abs(y) * rtol
    d0, d1 = _rms(y / scale), _rms(f / scale)
    h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 > 0, d1, 1.0))
    h0 = np.minimum(h0, T)
    f1, bad1 = fun(h0, y + h0[:, None] * f, ids)
    out.nfev[ids] += 1
    bad |= bad1
    d2 = _rms((f1 - f) / scale) / h0
    with np.errstate(divide="ignore"):
        h1 = np.where((d1 <= 1e-15) & (d2 <= 1e-15), np.maximum(1e-6, h0 * 1e-3),
                      (0.01 / np.maximum(d1, d2)) ** (1.0 / 8.0))
    h = np.minimum(np.minimum(np.minimum(100 * h0, h1), T), max_step)
    rejected = np.zeros(R, dtype=bool)
    k_next = np.ones(R, dtype=np.int64)  # the next grid sample to fill
    keep = ~bad
    out.left[ids[bad]] = True
    ids, t, y, f, h, rejected, k_next = (a[keep] for a in (ids, t, y, f, h, rejected, k_next))
    K = np.empty((_NX, R, n))
    while ids.size:
        m = ids.size
        Km = K[:, :m]
        min_step = 10.0 * np.abs(np.nextafter(t, np.inf) - t)
        h = np.minimum(h, max_step)
        over = t + h > T
        t_new = np.where(over, T, t + h)
        hh = np.where(over, T - t, h)
        bad = hh < min_step  # the step size collapsed: the single path will say why
        Km[0] = f
        hcol = hh[:, None]
        for s in range(1, _NS):
            dy = np.tensordot(_A[s, :s], Km[:s], 1) * hcol
            Km[s], b = fun(t + _C[s] * hh, y + dy, ids)
            bad |= b
        y_new = y + hcol * np.tensordot(_B, Km[:_NS], 1)
        Km[_NS], b = fun(t_new, y_new, ids)
        bad |= b
        out.nfev[ids] += _NS
        scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
        e5 = np.tensordot(_E5, Km[:_NS + 1], 1) / scale
        e3 = np.tensordot(_E3, Km[:_NS + 1], 1) / scale
        e5n, e3n = np.sum(e5 * e5, axis=1), np.sum(e3 * e3, axis=1)
        denom = e5n + 0.01 * e3n
        with np.errstate(invalid="ignore", divide="ignore"):
            err = np.where(denom > 0, np.abs(hh) * e5n / np.sqrt(denom * n), 0.0)
        bad |= ~np.isfinite(err)
        accept = (err < 1.0) & ~bad
        # dense output of the accepted steps that hold samples
        k_last = np.searchsorted(grid, t_new * (1 + 1e-14) + 1e-14, side="right")
        count = np.where(accept, k_last - k_next, 0)
        sub = np.nonzero(count > 0)[0]
        if sub.size:
            Ks = Km[:, sub]
            hs = hh[sub]
            hsc = hs[:, None]
            ys, ts = y[sub], t[sub]
            for s in range(_NS + 1, _NX):
                dy = np.tensordot(_A[s, :s], Ks[:s], 1) * hsc
                Ks[s], b = fun(ts + _C[s] * hs, ys + dy, ids[sub])
                bad[sub] |= b
            out.nfev[ids[sub]] += _NX - _NS - 1
            ok = ~bad[sub]
            dY = y_new[sub] - ys
            F = [dY, hsc * Ks[0] - dY, 2 * dY - hsc * (Ks[_NS] + Ks[0])]
            F += list(hsc[None] * np.tensordot(_D, Ks, 1))
            cnt = count[sub]
            for j in range(int(cnt.max())):
                sel = (cnt > j) & ok
                if not sel.any():
                    continue
                kk = k_next[sub][sel] + j
                x = ((grid[kk] - ts[sel]) / hs[sel])[:, None]
                val = np.zeros((kk.size, n))
                for i, Fi in enumerate(reversed(F)):
                    val += Fi[sel]
                    val *= x if i % 2 == 0 else (1.0 - x)
                val += ys[sel]
                out.Y[ids[sub][sel], kk] = val
            accept &= ~bad
        # step-size control (scipy's rule, per run)
        with np.errstate(divide="ignore"):
            grow = np.where(err == 0.0, _MAX_FACTOR,
                            np.minimum(_MAX_FACTOR, _SAFETY * err ** _EXPONENT))
            shrink = np.maximum(_MIN_FACTOR, _SAFETY * err ** _EXPONENT)
        grow = np.where(rejected, np.minimum(1.0, grow), grow)
        h = np.where(accept, hh * grow, hh * np.where(np.isfinite(shrink), shrink, _MIN_FACTOR))
        rejected = ~accept
        out.nsteps[ids[accept]] += 1
        out.nrejected[ids[~accept & ~bad]] += 1
        t = np.where(accept, t_new, t)
        y = np.where(accept[:, None], y_new, y)
        f = np.where(accept[:, None], Km[_NS], f)
        k_next = np.where(accept, k_last, k_next)
        finished = accept & (t_new >= T)
        out.done[ids[finished]] = True
        out.left[ids[bad]] = True
        keep = ~(finished | bad)
        if not keep.all():
            ids, t, y, f, h, rejected, k_next = (a[keep] for a in
                                                 (ids, t, y, f, h, rejected, k_next))
    return out
