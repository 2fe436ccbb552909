"""Stationary random response of the linear model to an ISO 8608 road, against travel speed.

Physics. The road is a stationary random process in space (X [m] in {S}) with the one-sided
displacement PSD G_d(n) [m^3] in spatial frequency n [cycles/m] over the band
[n_min, n_max] (``road.psd``, ``road.band``). At the travel speed v [m/s] the road under a
wheel is a process in time with the one-sided PSD G(f) = G_d(f / v) / v [m^2/Hz] at
f = v n [Hz]. Both wheels run over the same profile, the rear a / v seconds after the front,
so the four inputs of the linear model u = (U1, U2, dU1, dU2) are fully coherent: per unit of
the road's spectral amplitude at f (phases relative to the road under the CoM, the same
phasing as :func:`pinmm.linear.frequency_response`),

    u(f) = [e^{-j 2 pi n b}, e^{j 2 pi n (a - b)}, j 2 pi f e^{-j 2 pi n b},
            j 2 pi f e^{j 2 pi n (a - b)}],   n = f / v,

(2 pi n b = 2 pi f b / v: the phase lags of the rear and leads of the front axle). Each output
o has the phasor Y_o(f) = H_o(j 2 pi f) u(f) (H = C (j omega I - A)^-1 B + D), the one-sided
PSD S_o(f) = |Y_o(f)|^2 G(f) [unit^2/Hz] and the cross-spectra S_op(f) = Y_o conj(Y_p) G(f),
whose integrals over [v n_min, v n_max] are the variances and covariances. Substituting
f = v n, var_o = int_{n_min}^{n_max} |Y_o|^2 G_d(n) dn: the same spatial grid serves every
speed. The outputs are deviations from the operating point with a zero mean, so their RMS is
the standard deviation.

Quadrature (documented choice). Gauss-Legendre with 8 nodes per panel on panels that are
uniform in s(n) = ln(n / n_c) for n <= n_c and (n - n_c) / n_c above, n_c = 1 / a (a the
wheelbase [m]): logarithmic where G_d ~ n^-2 changes fastest, linear where the wheelbase
factor e^{j 2 pi n a} oscillates (period 1 / a in n). By default the panel width in s is the
smaller of 1/2 and the smallest damping ratio of the modes (a resonance of relative width
~2 zeta spans at least two panels at any speed); ``n_points`` overrides it. The result is
converged: doubling the number of nodes changes every RMS by less than 1e-4 relative
(tests/test_random_response.py; in practice ~1e-12).

Traction f [N] (the output "traction"). The linear model's outputs have no traction row, so it
is formed here from the
x row of the equations of motion: at the operating point (qdd* = 0, rates zero apart from
xd = v, on which the bias terms do not depend) the linearised traction is
f = M_x,(y,psi) [ydd, psidd] + M_x,(theta) K [ydd, psidd], with M the mass matrix
(:meth:`pinmm.MobileManipulator.mass_matrix`), K = d theta / d(y, psi) and [ydd, psidd] the
acceleration rows of A, B (equal to the implicit-function derivative of the servo system).

End-effector demand. ``rms["ee_error"]`` is the RMS of the norm of the end-effector error in
{S} [m], sqrt(var X + var Y). In the exact servo formulation it is zero (to rounding,
~1e-16 m): the arm pose is the inverse kinematics of the vehicle pose, so the tracking demand
is carried entirely by tau1, tau2 (whose RMS is reported).

Lift-off. The wheel load N_i [N] is modelled as a Gaussian process with mean the static load
N_i* at the operating point (``operating_point["wheel_loads"]``, preload and the arm's weight
share) and the standard deviation sigma_i above. P(N_i < 0) = Phi(-N_i* / sigma_i) is the
fraction of time wheel i would carry a negative load (i.e. be lifted off); the probability
that either wheel is unloaded at a random instant is exact for the bivariate Gaussian,
P1 + P2 - Phi2(-N1*/sigma1, -N2*/sigma2; rho), with rho the N1-N2 correlation from the
cross-spectrum and Phi2 by Owen's T function. Rice's formula gives the mean rate of lift-offs
(down-crossings of N_i = 0) nu_i = sigma_dNi / (2 pi sigma_i) exp(-N_i*^2 / (2 sigma_i^2))
[1/s].

Where it stops holding.
* Lift-off: the linear model has bilateral contact (the wheel may pull), while pinmm's
  simulation is unilateral. Once P(N_i < 0) is no longer negligible (rough roads: classes
  F and above at the higher speeds, or any class where sigma_i approaches N_i*) the real
  response is neither Gaussian nor linear, and the probabilities only indicate that lift-off
  occurs. Example 1, default band, one 120 s run each: class G at 1 m/s, P(either) = 1.6 %
  against 2.0 % of the time with a wheel airborne in pinmm.simulate (RMS N1 62.9 N against
  62.0 N); class H at 0.6 m/s, 4.1 % against 15 % before the arm's run stops at a
  singularity after 8.6 s.
* Large roughness: the spring deflections and angles stop being small (the paper's 3 cm road
  already shows ~10 % nonlinear amplitude changes), so the RMS drifts from the linear one.
* Near an impasse of the servo-constrained system (det S -> 0) the linearisation is refused
  (:func:`pinmm.linear.linearize` raises SingularityError); close to it the linear model's
  sensitivity is large and the range of validity shrinks to tiny roads.
* The road must be Gaussian and stationary for the probabilities (a harmonic superposition
  with many random phases is close to it) and its band must be stated with the result
  (``band``): velocity-dependent outputs (N1, N2, tau1, tau2, f) grow with n_max.
"""

from __future__ import annotations

import math
import numbers
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.special import ndtr, owens_t

from ..errors import InputError, NotSupportedError, ParameterError, SimulationError
from .._checks import params_or_default
from ..params import Params
from ..road import ISO8608Road
from ..system.model import MobileManipulator
from ..tasks import StraightLine, example_task
from ..results import (ResultIO, check_outputs, inputs_from_dict, inputs_to_dict,
                       read_params_task, task_dict)
from ..signals import units as _units
from ._common import _check_positive, _check_elbow, _short, params_of
from .model import LinearModel, linearize, model_with_params

__all__ = ["RandomResponse", "random_response", "RANDOM_SPECTRA"]

#: Values of ``random_response(..., spectrum=)``: "continuous" integrates the road's PSD (the
#: ensemble statistics); "harmonics" sums the realisation's own harmonic lines.
RANDOM_SPECTRA = ("continuous", "harmonics")

#: Gauss-Legendre nodes per panel.
_GL_NODES = 8
_GL_X, _GL_W = np.polynomial.legendre.leggauss(_GL_NODES)
#: Largest panel width in s (see the module docstring).
_MAX_PANEL = 0.5
#: Fewest panels in the band.
_MIN_PANELS = 8
#: Complex entries per chunk of the vectorised evaluation (speeds x nodes x outputs).
_CHUNK = 1_500_000
#: Above this condition number of the eigenvector matrix of A, solve (j omega I - A) x = B u
#: per frequency instead of using the modal decomposition.
_MAX_COND = 1e8


# ------------------------------------------------------------------------------- the grid
def _s_map(n, n_c):
    n = np.asarray(n, dtype=float)
    return np.where(n <= n_c, np.log(np.minimum(n, n_c) / n_c), (n - n_c) / n_c)


def _s_inverse(s, n_c):
    s = np.asarray(s, dtype=float)
    return np.where(s <= 0.0, n_c * np.exp(np.minimum(s, 0.0)), n_c * (1.0 + s))


def _quadrature(band, n_c: float, panels: int):
    """Nodes n (P,) [cycles/m] and weights w (P,) [cycles/m] of the composite Gauss-Legendre
    rule on ``panels`` panels uniform in s(n) over ``band`` (sum w g(n) ~ int g dn)."""
    s0, s1 = float(_s_map(band[0], n_c)), float(_s_map(band[1], n_c))
    edges = _s_inverse(np.linspace(s0, s1, panels + 1), n_c)
    edges[0], edges[-1] = band
    lo, hi = edges[:-1, None], edges[1:, None]
    half = 0.5 * (hi - lo)
    n = (lo + half * (1.0 + _GL_X[None, :])).ravel()
    w = (half * _GL_W[None, :]).ravel()
    return n, w


def _auto_panels(band, n_c: float, zeta_min: float) -> int:
    width = min(_MAX_PANEL, zeta_min) if zeta_min > 0 else _MAX_PANEL
    span = float(_s_map(band[1], n_c) - _s_map(band[0], n_c))
    return max(_MIN_PANELS, int(math.ceil(span / width)))


# ------------------------------------------------------------------------------- inputs
def _check_road(road, spectrum: str):
    """(psd, band, lines) of a road described by its spectrum; InputError otherwise."""
    if road is None:
        road = ISO8608Road()
    psd = getattr(road, "psd", None)
    has_band = hasattr(road, "band")
    if not callable(psd) or not has_band:
        missing = [m for m, ok in ((".psd(n)", callable(psd)), (".band", has_band)) if not ok]
        raise InputError(
            f"road = {_short(road)} cannot be used for a random response: it lacks "
            f"{' and '.join(missing)}. Give a road described by its spectrum -- an object "
            "with .psd(n) -> one-sided displacement PSD G_d(n) [m^3] at spatial frequencies n "
            "[cycles/m] and .band = (n_min, n_max) [cycles/m], such as "
            "pinmm.road.ISO8608Road (a harmonic or measured road has no PSD: use "
            "pinmm.linear.frequency_response or pinmm.simulate)")
    try:
        band = tuple(float(x) for x in road.band)
    except (TypeError, ValueError):
        band = ()
    if len(band) != 2 or not all(math.isfinite(x) for x in band) or not 0 < band[0] < band[1]:
        raise InputError(f"road.band = {_short(getattr(road, 'band', None))} is invalid: must "
                         "be (n_min, n_max) [cycles/m] with 0 < n_min < n_max, finite")
    lines = None
    if spectrum == "harmonics":
        fr, am = getattr(road, "frequencies", None), getattr(road, "amplitudes", None)
        if fr is None or am is None:
            raise InputError(
                f"spectrum='harmonics' needs a road realised as a sum of harmonics, with "
                f".frequencies n_k [cycles/m] and .amplitudes A_k [m] (e.g. "
                f"pinmm.road.ISO8608Road); {_short(road)} has "
                f"{'neither' if fr is None and am is None else 'only one'} of them")
        try:
            fr = np.asarray(fr, dtype=float).ravel()
            am = np.asarray(am, dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError("road.frequencies [cycles/m] and road.amplitudes [m] must be "
                             "arrays of numbers") from None
        if fr.size == 0 or fr.shape != am.shape:
            raise InputError(f"road.frequencies ({fr.size}) and road.amplitudes ({am.size}) "
                             "must be non-empty and of the same length")
        if not (np.all(np.isfinite(fr)) and np.all(fr > 0) and np.all(np.isfinite(am))):
            raise InputError("road.frequencies must be finite and > 0 cycles/m and "
                             "road.amplitudes finite [m]")
        if np.unique(fr).size != fr.size:
            raise InputError("road.frequencies must be distinct: harmonics of the same "
                             "frequency add coherently (combine them into one)")
        lines = (fr, am)
    return road, psd, band, lines


def _check_spectrum(spectrum) -> str:
    if spectrum not in RANDOM_SPECTRA:
        raise InputError(f"spectrum = {spectrum!r} is invalid: must be one of "
                         f"{list(RANDOM_SPECTRA)}")
    return spectrum


def _check_n_points(n_points):
    if n_points is None:
        return None
    if isinstance(n_points, (bool, np.bool_)) or not isinstance(n_points, numbers.Integral) \
            or n_points < _GL_NODES * _MIN_PANELS:
        raise InputError(f"n_points = {n_points!r} is invalid: must be None (automatic) or an "
                         f"integer >= {_GL_NODES * _MIN_PANELS} (rounded up to a multiple of "
                         f"{_GL_NODES}, the Gauss-Legendre nodes per panel)")
    return int(n_points)


def _psd_values(psd, n: np.ndarray) -> np.ndarray:
    try:
        G = np.asarray(psd(n), dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"road.psd(n) failed on the quadrature nodes: {exc}") from None
    if G.shape != n.shape or not np.all(np.isfinite(G)) or np.any(G < 0):
        raise InputError("road.psd(n) must return finite values >= 0 [m^3], one per spatial "
                         f"frequency n [cycles/m] (got shape {G.shape} for {n.shape})")
    return G


# ------------------------------------------------------------------------------- the kernel
class _Kernel:
    """Output phasors Y(n, v) (per unit road amplitude) of the linear model extended by the
    traction row, by the modal decomposition of A (or per-frequency solves when A's
    eigenvectors are ill-conditioned)."""

    def __init__(self, A, B, C, D, a: float, b: float, modal: bool | None = None):
        self.A, self.B, self.C, self.D = A, B, C, D
        self.a, self.b = a, b
        lam, V = np.linalg.eig(A)
        self.modal = bool(np.linalg.cond(V) < _MAX_COND) if modal is None else bool(modal)
        if self.modal:
            W = np.linalg.solve(V, B.astype(complex))
            self.lam, self.W1, self.W2 = lam, W[:, :2], W[:, 2:]
            self.CV = C @ V

    def wheel_phases(self, n):
        """(P, 2) e^{-j 2 pi n b}, e^{j 2 pi n (a - b)}: the rear and front wheel's phase."""
        return np.exp(2j * np.pi * np.multiply.outer(n, [-self.b, self.a - self.b]))

    def phasors(self, n: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Y (K, P, n_out) at the speeds v (K,) [m/s] and spatial frequencies n (P,)."""
        ph = self.wheel_phases(n)                                 # (P, 2)
        jw = 2j * np.pi * np.multiply.outer(v, n)                 # (K, P)
        d = ph @ self.D[:, :2].T, ph @ self.D[:, 2:].T            # (P, n_out) each
        if self.modal:
            a1, a2 = ph @ self.W1.T, ph @ self.W2.T               # (P, 4)
            m = (a1[None] + jw[..., None] * a2[None]) / (jw[..., None] - self.lam)
            Y = m @ self.CV.T
        else:
            u = np.concatenate([np.broadcast_to(ph, jw.shape + (2,)),
                                jw[..., None] * ph[None]], axis=-1)      # (K, P, 4)
            Z = jw[..., None, None] * np.eye(4) - self.A
            X = np.linalg.solve(Z, (u @ self.B.T)[..., None])[..., 0]
            Y = X @ self.C.T
        return Y + d[0][None] + jw[..., None] * d[1][None]


def _traction_row(lm: LinearModel, mm: MobileManipulator):
    """C, D rows (1, 4) of the traction f [N] (see the module docstring)."""
    M = mm.mass_matrix(lm.operating_point["q"])
    row = M[0, 1:3] + M[0, 3:] @ lm.K
    return (row @ lm.A[2:])[None], (row @ lm.B[2:])[None]


def _bivariate_lower(h, k, rho):
    """P(X < h, Y < k) for standard normals of correlation rho (arrays), by Owen's T:
    Phi2 = (Phi(h) + Phi(k)) / 2 - T(h, a_h) - T(k, a_k) - beta (h, k != 0), clipped to the
    Frechet bounds; rho = +-1 in closed form."""
    h, k, rho = np.broadcast_arrays(np.asarray(h, float), np.asarray(k, float),
                                    np.asarray(rho, float))
    Ph, Pk = ndtr(h), ndtr(k)
    out = np.empty(h.shape)
    one = np.abs(rho) >= 1.0 - 1e-14
    out[one & (rho > 0)] = np.minimum(Ph, Pk)[one & (rho > 0)]
    out[one & (rho < 0)] = np.maximum(0.0, Ph + Pk - 1.0)[one & (rho < 0)]
    g = ~one
    if np.any(g):
        hh, kk, rr = h[g], k[g], rho[g]
        s = np.sqrt(1.0 - rr * rr)
        beta = np.where((hh * kk > 0) | ((hh * kk == 0) & (hh + kk >= 0)), 0.0, 0.5)
        with np.errstate(divide="ignore", invalid="ignore"):
            ah = (kk - rr * hh) / (hh * s)
            ak = (hh - rr * kk) / (kk * s)
        val = 0.5 * (Ph[g] + Pk[g]) - owens_t(hh, ah) - owens_t(kk, ak) - beta
        out[g] = val
    return np.clip(out, np.maximum(0.0, Ph + Pk - 1.0), np.minimum(Ph, Pk))


# ------------------------------------------------------------------------------- result
@dataclass(eq=False)
class RandomResponse(ResultIO):
    """Stationary random response of the linear model to a random road, per travel speed.

    Attributes:
        speeds: (K,) travel speeds v = v_f [m/s].
        road: the road object (its ``band`` and ``psd`` define the excitation).
        band: (n_min, n_max) [cycles/m]; the time-frequency band at speed v is
            [v n_min, v n_max] [Hz].
        spectrum: "continuous" (the road's PSD: ensemble statistics) or "harmonics" (the
            realisation's harmonic lines: its long-run mean square).
        names: output names in the order of ``covariance``: the linear model's outputs (y,
            psi, theta1, theta2, tau1, tau2, N1, N2, ee_error_X, ee_error_Y) and "traction"
            (f at the rear axle, horizontal in {S}; the signal of that name).
        units: unit of each name (and of "ee_error").
        rms: dict name -> (K,) standard deviation about the mean, SI units (``units``), for
            every name and "ee_error" (RMS of the end-effector error vector's norm in {S},
            zero to rounding in the servo formulation).
        covariance: (K, n, n) covariance of the outputs ``names`` [unit_i unit_j].
        mean_wheel_loads: (2,) static wheel loads N1*, N2* at the operating point [N].
        wheel_load_correlation: (K,) correlation coefficient of N1 and N2 [-].
        lift_off_probability_wheel: (K, 2) P(N_i < 0) = Phi(-N_i* / sigma_i) [-].
        lift_off_probability: (K,) P(N1 < 0 or N2 < 0), exact for the bivariate Gaussian
            (see the module docstring) [-].
        lift_off_rate: (K, 2) mean rate of lift-offs of each wheel (Rice) [1/s].
        linear_model: the :class:`LinearModel` used (linearised once: it does not depend on
            v when v_f = v).
        n_points: quadrature nodes per speed ("continuous") or harmonic lines.
        interaction, elbow, task, params: the inputs (``task`` and ``params`` at the
            linearisation speed).
        wall_time: computing time [s].

    The table (:meth:`table`, :meth:`to_csv`, :meth:`to_pandas`): ``v`` [m/s], the RMS of
    every output (``rms``, SI units), ``lift_off_probability``, ``lift_off_probability_rear``
    / ``_front``, ``lift_off_rate_rear`` / ``_front`` [1/s], ``wheel_load_correlation``.
    """

    speeds: np.ndarray
    road: object
    band: tuple
    spectrum: str
    names: tuple
    units: dict
    rms: dict
    covariance: np.ndarray
    mean_wheel_loads: np.ndarray
    wheel_load_correlation: np.ndarray
    lift_off_probability_wheel: np.ndarray
    lift_off_probability: np.ndarray
    lift_off_rate: np.ndarray
    linear_model: LinearModel
    n_points: int
    interaction: bool
    elbow: int
    task: StraightLine
    params: Params
    wall_time: float = 0.0
    _kernel: _Kernel | None = field(default=None, repr=False, compare=False)
    _nodes: tuple | None = field(default=None, repr=False, compare=False)

    kind = "random_response"
    index = "v"
    plot_outputs = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2", "traction")
    plot_prefix = "RMS of "

    def table(self) -> dict:
        """The RMS and lift-off columns per speed (see the class docstring)."""
        P, rate = self.lift_off_probability_wheel, self.lift_off_rate
        return {"v": np.asarray(self.speeds, dtype=float), **self.rms,
                "lift_off_probability": self.lift_off_probability,
                "lift_off_probability_rear": P[:, 0], "lift_off_probability_front": P[:, 1],
                "lift_off_rate_rear": rate[:, 0], "lift_off_rate_front": rate[:, 1],
                "wheel_load_correlation": self.wheel_load_correlation}

    def to_dict(self) -> dict:
        """A JSON-serialisable dict: the inputs (the road by its ``to_dict()``), every array,
        the covariance and the quadrature nodes (so :meth:`psd` works after loading)."""
        n, G = self._nodes
        return {"kind": self.kind, "road": inputs_to_dict(self.road)["road"],
                "params": self.params.to_dict(),
                "task": task_dict(self.task),
                "interaction": self.interaction, "elbow": self.elbow,
                "spectrum": self.spectrum, "band": list(self.band), "names": list(self.names),
                "units": dict(self.units), "n_points": self.n_points,
                "wall_time": self.wall_time,
                "arrays": {k: np.asarray(v).tolist() for k, v in self.table().items()},
                "covariance": self.covariance.tolist(),
                "mean_wheel_loads": self.mean_wheel_loads.tolist(),
                "nodes": n.tolist(), "psd": G.tolist(),
                **({} if self.linear_model.arm is None else
                   {"arm": repr(self.linear_model.arm)})}

    @classmethod
    def from_dict(cls, d, where: str = "the dict") -> "RandomResponse":
        """The random response that :meth:`to_dict` gave ``d`` (the linear model linearised
        again from the inputs; the arrays as saved).

        d: the dict; where: what to name in error messages (the file).

        Raises:
            InputError: a field is missing or invalid (named in the message).
        """
        if not isinstance(cls._check_kind(d, where).get("arrays"), dict):
            raise InputError(f"{where}: arrays are missing")
        if d.get("arm"):
            raise NotSupportedError(
                f"{where}: the random response of a URDF arm ({d['arm']}) cannot be read back: "
                "the file does not hold the arm to linearise again (issue 19); compute it "
                "again with pinmm.random_response(..., model=MobileManipulator(params, arm=...))")
        params, task = read_params_task(d, where)
        road = inputs_from_dict({"road": d.get("road")}, where)["road"]
        arr = {k: np.asarray(v, dtype=float) for k, v in d["arrays"].items()}
        names = tuple(d.get("names", ()))
        missing = [k for k in ("v", "lift_off_probability") + names if k not in arr]
        if missing:
            raise InputError(f"{where}: arrays lack {missing}")
        interaction, elbow = bool(d.get("interaction", True)), _check_elbow(d.get("elbow", 1))
        lp = params.replace(v=params.v, v_f=params.v)
        lm = linearize(task, lp, interaction=interaction, elbow=elbow)
        kern = _Kernel(lm.A, lm.B, *_with_traction(lm, lp)[1:3], params.a, params.b)
        return cls(
            speeds=arr["v"], road=road, band=tuple(d["band"]), spectrum=str(d["spectrum"]),
            names=names, units=dict(d.get("units", {})),
            rms={k: arr[k] for k in names + ("ee_error",)},
            covariance=np.asarray(d["covariance"], dtype=float),
            mean_wheel_loads=np.asarray(d["mean_wheel_loads"], dtype=float),
            **_lift_off_fields(arr),
            linear_model=lm, n_points=int(d.get("n_points", 0)), interaction=interaction,
            elbow=elbow, task=task, params=params, wall_time=float(d.get("wall_time", 0.0)),
            _kernel=kern, _nodes=(np.asarray(d["nodes"], dtype=float),
                                  np.asarray(d["psd"], dtype=float)))

    @classmethod
    def _from_columns(cls, cols: dict, where: str, *, road=None, params: Params | None = None,
                      task=None, interaction: bool = True, elbow: int = 1,
                      spectrum: str = "continuous") -> "RandomResponse":
        """The response of the CSV columns ``cols`` (RMS and lift-off columns), the inputs
        given (a CSV holds no covariance: it is NaN; :meth:`psd` needs a JSON file)."""
        params = params_or_default(params)
        task = (example_task(1) if task is None else task).with_speed(params.v)
        lp = params.replace(v=params.v, v_f=params.v)
        lm = linearize(task, lp, interaction=interaction, elbow=elbow)
        names = _with_traction(lm, lp)[0]
        arr = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
        missing = [k for k in ("v", "lift_off_probability", "ee_error") + names
                   if k not in arr]
        if missing:
            raise InputError(f"{where}: lacks the columns {missing}")
        K = arr["v"].size
        return cls(
            speeds=arr["v"], road=road, band=tuple(getattr(road, "band", (math.nan,) * 2)),
            spectrum=spectrum, names=names, units=dict(zip(names + ("ee_error",),
                                                           _units(names + ("ee_error",)))),
            rms={k: arr[k] for k in names + ("ee_error",)},
            covariance=np.full((K, len(names), len(names)), np.nan),
            mean_wheel_loads=np.asarray(lm.operating_point["wheel_loads"], dtype=float),
            **_lift_off_fields(arr),
            linear_model=lm, n_points=0, interaction=bool(interaction), elbow=int(elbow),
            task=lm.task, params=params)

    def psd(self, name: str, speed: float):
        """One-sided PSD of output ``name`` at ``speed`` (one of ``speeds``) [m/s].

        Returns (f, S): f (P,) the time frequencies v n [Hz] of the quadrature nodes over the
        band [v n_min, v n_max], and S (P,) the PSD |Y(f)|^2 G_d(f / v) / v [unit^2/Hz] of the
        road's continuous PSD (also for ``spectrum="harmonics"``, whose lines it smooths);
        for "ee_error" the sum of the X and Y error PSDs in {S} [m^2/Hz]."""
        if name != "ee_error" and name not in self.names:
            raise InputError(f"unknown output {name!r}; valid: {list(self.names)} and "
                             "'ee_error'")
        try:
            v = float(speed)
        except (TypeError, ValueError):
            raise InputError(f"speed = {_short(speed)} is invalid: must be one of the speeds "
                             "[m/s]") from None
        hit = np.flatnonzero(np.abs(self.speeds - v) <= 1e-12 * max(1.0, abs(v)))
        if hit.size == 0:
            raise InputError(f"speed = {v!r} m/s is not one of the response's speeds "
                             f"({self.speeds.size} in [{self.speeds.min():g}, "
                             f"{self.speeds.max():g}] m/s); compute random_response at it")
        n, G = self._nodes
        Y = self._kernel.phasors(n, np.array([v]))[0]
        rows = ([self.names.index("ee_error_X"), self.names.index("ee_error_Y")]
                if name == "ee_error" else [self.names.index(name)])
        S = np.sum(np.abs(Y[:, rows]) ** 2, axis=1) * G / v
        return v * n, S

    def _default_label(self) -> str:
        return ""

    def plot(self, outputs=None, axes=None, lift_off: bool = True, **style):
        """RMS of ``outputs`` against the travel speed v [m/s], one axis each (display units
        of the registry: angles in degrees), and (``lift_off``) the probability that a wheel
        is unloaded on a logarithmic axis. Returns the axes; draws without a display (Agg),
        shows nothing.

        Args:
            outputs: names of :attr:`rms` (default y, psi, theta1, theta2, tau1, tau2, N1, N2,
                traction).
            axes: matplotlib Axes, one per output and one more with ``lift_off`` (default a
                new figure).
            lift_off: add the axis of the lift-off probabilities.
            style: matplotlib line options.
        """
        if outputs is not None:
            outputs = check_outputs(outputs, list(self.rms))
        outputs, axes = self._plot_series(outputs, axes, int(bool(lift_off)), style)
        if lift_off:
            order = np.argsort(self.speeds)
            v = self.speeds[order]
            ax = axes[len(outputs)]
            P = self.lift_off_probability_wheel[order]
            floor = np.finfo(float).tiny
            ax.semilogy(v, np.maximum(P[:, 0], floor), label="rear, P(N1 < 0)")
            ax.semilogy(v, np.maximum(P[:, 1], floor), label="front, P(N2 < 0)")
            ax.semilogy(v, np.maximum(self.lift_off_probability[order], floor), "k--",
                        label="either wheel")
            ax.set_ylabel("P(unloaded) [-]")
            ax.legend(fontsize="small")
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("travel speed v = v_f [m/s]")
        axes[0].set_title(f"random response ({self.spectrum}), band {self.band[0]:g}-"
                          f"{self.band[1]:g} cycles/m, "
                          f"{'with' if self.interaction else 'without'} interaction")
        return axes


def _lift_off_fields(arr: dict) -> dict:
    """The lift-off fields of a :class:`RandomResponse` from its table's columns (private)."""
    return {"wheel_load_correlation": arr["wheel_load_correlation"],
            "lift_off_probability_wheel": np.column_stack([arr["lift_off_probability_rear"],
                                                           arr["lift_off_probability_front"]]),
            "lift_off_probability": arr["lift_off_probability"],
            "lift_off_rate": np.column_stack([arr["lift_off_rate_rear"],
                                              arr["lift_off_rate_front"]])}


def _with_traction(lm: LinearModel, lp: Params):
    """(names, C, D, units) of ``lm``'s outputs extended by the traction row "traction" [N]
    (private)."""
    names = tuple(lm.output_names)
    mm = lm.problem("the random response's traction").mm if lm.urdf_arm else \
        MobileManipulator(lp)
    Cf, Df = _traction_row(lm, mm)
    names = names + ("traction",)
    units = dict(zip(names, _units(names)))
    units["ee_error"] = "m"
    return names, np.vstack([lm.C, Cf]), np.vstack([lm.D, Df]), units


# ------------------------------------------------------------------------------- function
def random_response(speeds, task=None, road=None, params: Params | None = None,
                    interaction: bool = True, elbow: int = 1, n_points: int | None = None,
                    spectrum: str = "continuous", *, model=None) -> RandomResponse:
    """RMS response, output PSDs and lift-off probability on a random road against speed.

    The physics, the quadrature and the limits of validity are in the module docstring of
    :mod:`pinmm.linear.random`: the road is a stationary random process in space with the
    one-sided PSD G_d(n) [m^3]; at speed v the road under a wheel has the time PSD
    G(f) = G_d(f / v) / v [m^2/Hz]; the wheels see the same profile a / v apart (coherent
    inputs); S_o(f) = |H_o(j 2 pi f) u(f)|^2 G(f) and var_o = int S_o df over
    [v n_min, v n_max]. The linear model is linearised once (v_f = v makes it independent of v).

    Frames and units: y, psi (vehicle heave and pitch) and the end-effector error in the world
    frame {S} (X forward, Y up); theta1, theta2 [rad]; tau1, tau2 [N m]; N1, N2 (wheel loads,
    rear / front) and traction (f) [N]; every RMS is a standard deviation in SI units.

    Args:
        speeds: travel speeds v [m/s] (finite, > 0), any shape (flattened); v_f = v.
        task: a level line Y = beta in {S} (alpha = 0, beta [m]); its v_f is replaced by each
            v. Default Example 1.
        road: a road described by its spectrum: ``.psd(n)`` [m^3] at n [cycles/m] and
            ``.band`` (n_min, n_max) [cycles/m], e.g. :class:`pinmm.road.ISO8608Road`
            (default: class C, band 0.05-10 cycles/m).
        params: parameters (Table I by default); a, b [m] give the wheelbase phasing; U0 and
            wavelength are unused.
        interaction, elbow: as for :func:`linearize`.
        n_points: quadrature nodes (None: automatic, see the module docstring; else an
            integer >= 64, rounded up to a multiple of 8). Ignored for "harmonics".
        spectrum: "continuous" (default: the expectation over all roads of the PSD) or
            "harmonics": sum over the realisation's lines (``road.frequencies`` n_k
            [cycles/m], ``road.amplitudes`` A_k [m]) of A_k^2 / 2 |Y(n_k)|^2 -- the long-run
            mean square of this road's steady-state linear response (exactly the mean square
            over a whole number of ``road.repeat_length`` when n_min / dn + 1/2 is an
            integer); for a single harmonic it is frequency_response's amplitude^2 / 2.
        model: a prebuilt :class:`pinmm.MobileManipulator`, e.g. a URDF arm's (see
            :func:`linearize`; ``params`` default to its own): the outputs are then the
            linear model's (``output_names`` (n): theta3, tau3, tool_angle_error for n = 3).
            Such a response saved to a file is refused on reading (NotSupportedError: the
            file does not hold the arm).

    Returns:
        A :class:`RandomResponse`.

    Raises:
        InputError: a speed is not a finite number > 0 m/s (or so large that the response
            overflows), the road has no ``.psd`` / ``.band`` (non-random roads), an option is
            invalid, or the task is not level with v_f = v (from :func:`linearize`).
        ParameterError: a static wheel load at the operating point is <= 0 N.
        SimulationError: the linear model is unstable (no stationary response).
        ReachError, SingularityError: from :func:`linearize` (line out of reach, impasse).
    """
    start = time.perf_counter()
    params = params_of(params, model)
    sp = _check_positive(speeds, "speeds", "m/s")
    spectrum = _check_spectrum(spectrum)
    n_points = _check_n_points(n_points)
    road, psd, band, lines = _check_road(road, spectrum)
    task = example_task(1) if task is None else task
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    v0 = params.v
    lp = params.replace(v=v0, v_f=v0)
    lm = linearize(task.with_speed(v0), lp, interaction=interaction, elbow=elbow,
                   model=None if model is None else model_with_params(model, lp))
    lam = lm.eigenvalues
    if np.any(lam.real >= 0):
        raise SimulationError(
            "the linear model is unstable (eigenvalues " + ", ".join(f"{z:.4g}" for z in lam)
            + " 1/s): there is no stationary random response")
    N_static = np.asarray(lm.operating_point["wheel_loads"], dtype=float)
    if np.any(N_static <= 0):
        raise ParameterError(
            f"static wheel loads N* = ({N_static[0]:.6g}, {N_static[1]:.6g}) N at the operating "
            "point: a wheel carries no load before any road excitation, so the linear "
            "(two-wheel contact) model does not apply")
    # the traction row appended to the linear model's outputs
    names, C, D, units = _with_traction(lm, lp)
    kern = _Kernel(lm.A, lm.B, C, D, params.a, params.b)
    if spectrum == "continuous":
        zeta = -lam.real / np.abs(lam)
        n_c = 1.0 / params.a
        panels = (_auto_panels(band, n_c, float(np.min(zeta))) if n_points is None
                  else -(-n_points // _GL_NODES))
        n, w = _quadrature(band, n_c, panels)
        G = _psd_values(psd, n)
        c = w * G                                   # [m^2] per node: sum c |Y|^2 = var
    else:
        n, A_k = lines
        G = _psd_values(psd, n)                     # for .psd() only
        c = 0.5 * A_k ** 2                          # [m^2] per harmonic line
    P, nout = n.size, len(names)
    iN = [names.index("N1"), names.index("N2")]
    cov = np.empty((sp.size, nout, nout))
    dvar = np.empty((sp.size, 2))
    step = max(1, _CHUNK // (P * nout))
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(0, sp.size, step):
            v = sp[i:i + step]
            Y = kern.phasors(n, v)                               # (k, P, nout)
            Yc = Y * c[None, :, None]
            cov[i:i + step] = (np.swapaxes(Yc, 1, 2) @ Y.conj()).real
            om2 = (2.0 * np.pi * np.multiply.outer(v, n)) ** 2   # (k, P)
            dvar[i:i + step] = np.einsum("kp,kpi->ki", om2, (np.abs(Y[..., iN]) ** 2)
                                         * c[None, :, None])
    bad = np.flatnonzero(~(np.all(np.isfinite(cov), axis=(1, 2))
                           & np.all(np.isfinite(dvar), axis=1)))
    if bad.size:
        shown = ", ".join(f"speeds[{j}] = {sp[j]:g} m/s" for j in bad[:5])
        raise InputError(f"{shown}: the excitation frequencies up to v n_max = "
                         f"{sp[bad[0]] * band[1]:.3g} Hz are too large for floating point (the "
                         "response overflows to inf/NaN); give speeds of a physical size")
    var = np.maximum(np.diagonal(cov, axis1=1, axis2=2), 0.0)
    rms = {nm: np.sqrt(var[:, j]) for j, nm in enumerate(names)}
    rms["ee_error"] = np.sqrt(rms["ee_error_X"] ** 2 + rms["ee_error_Y"] ** 2)
    sig = np.stack([rms["N1"], rms["N2"]], axis=1)                  # (K, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = np.where(sig[:, 0] * sig[:, 1] > 0,
                       cov[:, iN[0], iN[1]] / (sig[:, 0] * sig[:, 1]), 0.0)
        rho = np.clip(rho, -1.0, 1.0)
        h = np.where(sig > 0, -N_static[None, :] / sig, -np.inf)
        P_w = ndtr(h)
        rate = np.where(sig > 0, np.sqrt(np.maximum(dvar, 0.0)) / (2 * np.pi * sig)
                        * np.exp(-0.5 * h ** 2), 0.0)
    both = _bivariate_lower(np.maximum(h[:, 0], -1e300), np.maximum(h[:, 1], -1e300), rho)
    either = np.clip(P_w[:, 0] + P_w[:, 1] - both, 0.0, 1.0)
    wall = time.perf_counter() - start
    return RandomResponse(
        speeds=sp, road=road, band=band, spectrum=spectrum, names=names, units=units, rms=rms,
        covariance=cov, mean_wheel_loads=N_static, wheel_load_correlation=rho,
        lift_off_probability_wheel=P_w, lift_off_probability=either, lift_off_rate=rate,
        linear_model=lm, n_points=P, interaction=lm.interaction, elbow=lm.elbow, task=lm.task,
        params=params, wall_time=wall, _kernel=kern, _nodes=(n, G))
