"""The steppers of the driver (:mod:`pinmm.integrate.driver`): scipy's, a lighter LSODA, and
VODE's Adams method (functional or Newton iteration).

:class:`LSODA` is scipy's ``scipy.integrate.LSODA`` with three costs of its Python layer
taken out, the arithmetic unchanged (same steps, same interpolant, bit for bit):

* the right-hand side is handed to the ODEPACK wrapper as it is (scipy wraps it in two more
  Python functions that count the calls and convert the result: the formulations return float
  arrays and count their own calls);
* a step is one call of the ODEPACK wrapper with the arguments scipy's ``OdeSolver.step``,
  ``LSODA._step_impl`` and ``ode``'s ``lsoda.run`` would hand it (three Python layers);
* the dense output of a step is a small :class:`Nordsieck` object (scipy's builds a
  ``DenseOutput`` with a checked ``__call__``, about 10 us a step, as much as the step).

:class:`Adams` steps VODE's non-stiff method the same way (``integrator="Adams"``). Both read
ODEPACK's and VODE's work arrays as scipy's own LSODA class does (the Nordsieck history from
``rwork[20:]``, the order and step sizes from ``iwork[13:15]`` and ``rwork[10:12]``).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA as _SCIPY_LSODA, OdeSolver, RK45, Radau, ode

__all__ = ["INTEGRATORS", "LSODA", "Adams", "AdamsNewton", "Nordsieck"]

def _NO_JACOBIAN():
    """The Jacobian placeholder that scipy's LSODA hands ODEPACK (jt = 2: none given)."""


_POWERS = [np.arange(k + 1) for k in range(13)]  # LSODA's and VODE's orders are <= 12


def _histories(rwork: np.ndarray, n: int) -> list:
    """The Nordsieck history of each order as a view (n, order + 1) of an ODEPACK or VODE
    work array ``rwork`` (from its 21st entry; written in place at every step) for n states:
    a step's dense output copies the one of its order (C-ordered, as the history's transpose
    copied)."""
    return [rwork[20:20 + (order + 1) * n].reshape(order + 1, n).T
            for order in range(min(len(_POWERS), (rwork.size - 20) // n))]


class Nordsieck:
    """LSODA's (or VODE's) interpolant over its last step:
    y(t) = yh @ ((t - t1) / h)^(0..order), with yh (n, order + 1) the Nordsieck history scaled
    with the step h [s] at the step's end t1 [s] (the same arithmetic as scipy's
    ``LsodaDenseOutput``). Called with a time [s] (float) it gives the state (n,); with an
    array of times (m,), the states (n, m)."""

    __slots__ = ("t", "h", "yh", "p")

    def __init__(self, t: float, h: float, yh: np.ndarray, order: int):
        self.t, self.h, self.yh, self.p = t, h, yh, _POWERS[order]

    def __call__(self, t):
        if type(t) is np.ndarray and t.ndim:
            x = ((t - self.t) / self.h) ** self.p[:, None]
        else:
            x = ((t - self.t) / self.h) ** self.p
        return np.dot(self.yh, x)


class LSODA(_SCIPY_LSODA):
    """scipy's LSODA stepper calling ``fun(t, y)`` (which must return a float array) directly,
    with a :class:`Nordsieck` dense output (the module docstring).

    Args (scipy's): fun: the right-hand side; t0 [s], y0: the initial time and state;
    t_bound [s]: the end; options: rtol, atol, ... as for ``scipy.integrate.LSODA``.
    """

    def __init__(self, fun, t0, y0, t_bound, **options):
        super().__init__(fun, t0, y0, t_bound, **options)
        self._lsoda_solver.f = fun
        integrator = self._lsoda_solver._integrator
        self._iwork, self._rwork = integrator.iwork, integrator.rwork
        self._integrator, self._fun_raw = integrator, fun
        self._y_work = self._lsoda_solver._y
        self._jac = self._lsoda_solver.jac or _NO_JACOBIAN
        self._histories = _histories(self._rwork, self.n)

    def step(self):
        """One LSODA step (itask 5: never past t_bound): scipy's ``OdeSolver.step``,
        ``LSODA._step_impl`` and ``ode``'s ``lsoda.run`` in one call of the ODEPACK wrapper
        with the same arguments (the same step, bit for bit; the same warning on a failure).
        Returns None or the failure's message (the status "failed")."""
        if self.status != "running":
            raise RuntimeError("Attempt to step on a failed or finished solver.")
        if self.t == self.t_bound:
            self.t_old, self.status = self.t, "finished"
            return None
        ig = self._integrator
        rtol, atol, _, istate, rwork, iwork, jt = ig.call_args
        y1, t1, istate = ig.runner(self._fun_raw, self._y_work, self.t, self.t_bound, rtol,
                                   atol, 5, istate, rwork, iwork, self._jac, jt, (), 1, (),
                                   ig.state_doubles, ig.state_ints)
        ig.istate = istate
        if istate < 0:
            warnings.warn(f"{type(ig).__name__}: "
                          f"{ig.messages.get(istate, f'Unexpected istate={istate:d}')}",
                          stacklevel=2)
            ig.success = 0
            self.status = "failed"
            return "Unexpected istate in LSODA."
        ig.call_args[3] = ig.istate = 2
        ig.success = 1
        self._y_work = y1
        self.t_old, self.t = self.t, t1
        self.y = y1.copy()  # the wrapper reuses y1's memory
        self.njev = self.nlu = iwork[12]
        if self.direction * (t1 - self.t_bound) >= 0:
            self.status = "finished"
        return None

    def dense_output(self):
        """The interpolant of the last step (a :class:`Nordsieck`; scipy's
        ``_dense_output_impl``: the history up to the order of the last step, its last
        column rescaled when the order is to drop)."""
        rwork, iwork = self._rwork, self._iwork
        order, following = iwork.item(13), iwork.item(14)
        h = rwork.item(11)
        yh = self._histories[order].copy()
        if following < order:
            yh[:, -1] *= (h / rwork[10]) ** order
        return Nordsieck(self.t, h, yh, order)


class Adams(OdeSolver):
    """VODE's variable-order (1 to 12) Adams-Moulton method with functional iteration (no
    Jacobian), from scipy's ``ode("vode", method="adams")``, one step at a time (never past
    t_bound) with a :class:`Nordsieck` dense output: the non-stiff method for right-hand
    sides that LSODA's stiffness test sends to its BDF method needlessly. (scipy's VODE is
    re-entrant since it was translated to C; with an older scipy, whose VODE is Fortran with
    global state, run one Adams integration at a time per process.)

    Args: fun: the right-hand side ``fun(t, y)`` (a float array); t0 [s], y0: the initial
    time and state; t_bound [s]: the end; rtol, atol: the tolerances (atol a scalar or per
    component); extraneous: other scipy options, ignored.
    """

    #: VODE's corrector iteration: functional (False) or Newton's (True, :class:`AdamsNewton`)
    newton = False
    #: the highest order VODE may use (12: VODE's own limit for Adams)
    max_order = 12

    def __init__(self, fun, t0, y0, t_bound, rtol=1e-3, atol=1e-6, **extraneous):
        super().__init__(fun, t0, y0, t_bound, vectorized=False)
        self._raised = None
        n = self.y.size

        def guarded(t, y):
            # VODE calls the right-hand side again after it raised, with the exception still
            # set (a SystemError then): it is kept here, VODE gets nan, and the step raises it
            if self._raised is not None:
                return np.full(n, math.nan)
            try:
                return fun(t, y)
            except BaseException as exc:
                self._raised = exc
                return np.full(n, math.nan)

        solver = ode(guarded)
        solver.set_integrator("vode", method="adams", rtol=rtol, atol=atol,
                              with_jacobian=self.newton, order=self.max_order,
                              nsteps=2 ** 31 - 1)
        solver.set_initial_value(self.y, t0)
        integrator = solver._integrator
        integrator.rwork[0] = self.t_bound  # itask 5: one step, never past t_bound
        integrator.call_args[2] = 5
        self._solver, self._integrator = solver, integrator
        self._histories = _histories(integrator.rwork, self.n)

    def _step_impl(self):
        solver = self._solver
        t_old = solver.t
        solver._y, solver.t = self._integrator.run(solver.f, lambda: None, solver._y, solver.t,
                                                   self.t_bound, solver.f_params,
                                                   solver.jac_params)
        if self._raised is not None:
            raised, self._raised = self._raised, None
            raise raised
        if not solver.successful():
            return False, "VODE (Adams) failed"
        total = float(solver._y.sum())  # finite only when every entry is
        if not solver.t > t_old or total - total != 0.0:  # VODE reports success on a nan RHS
            return False, (f"VODE (Adams) made no progress at t = {t_old:.9g} s (the right-hand "
                           f"side is not finite there)")
        self.t = solver.t
        self.y = solver._y.copy()
        return True, None

    def dense_output(self):
        """The interpolant of the last step: VODE's Nordsieck history of the order last used,
        scaled with the step last used."""
        order = self._integrator.iwork.item(13)
        return Nordsieck(self.t, self._integrator.rwork.item(10),
                         self._histories[order].copy(), order)


class AdamsNewton(Adams):
    """VODE's Adams method (as :class:`Adams`) with Newton's iteration on the corrector, the
    Jacobian by VODE's finite differences, kept while the iteration converges
    (``ode("vode", method="adams", with_jacobian=True)``, VODE's MF = 12), and orders up to 6
    (the higher Adams orders' small stability regions cost rejected steps on a mildly stiff
    closed loop). On the closed loops of Examples 1 and 2 under PD + gravity (one fast,
    damped mode near -150 1/s) it needs about half the right-hand-side calls of the
    functional iteration (Example 1 under PDGravity(400, 40), 10 s: 2821 calls, the
    Jacobians' included, instead of 5989, at the same error against a tight reference),
    under computed torque about 0.6; not on every problem (a linear system with such a mode
    can take more steps than :class:`Adams`)."""

    newton = True
    max_order = 6


#: The steppers accepted by ``simulate(..., integrator=...)``.
INTEGRATORS = {"LSODA": LSODA, "DOP853": DOP853, "RK45": RK45, "Radau": Radau, "BDF": BDF,
               "Adams": Adams, "AdamsNewton": AdamsNewton}
