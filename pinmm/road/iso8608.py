"""ISO 8608 random road profiles as seeded harmonic superpositions.

The one-sided displacement PSD in spatial frequency n [cycles/m] is
G_d(n) = G_d(n0) (n / n0)^(-2), n0 = 0.1 cycles/m, with the class geometric means G_d(n0) of
:data:`ISO8608_CLASSES`. A realisation over the band [n_min, n_max] is

    U(X) = sum_{k=0}^{N-1} sqrt(2 G_d(n_k) dn) cos(2 pi n_k X + phi_k),   X [m] in {S},

on the midpoint grid of N = ``n_harmonics`` equal bins:

    dn = (n_max - n_min) / N,   n_k = n_min + (k + 1/2) dn,   k = 0 .. N - 1,

with phases ``phi = 2 pi numpy.random.default_rng(seed).random(N)`` (independent, uniform on
[0, 2 pi), numpy's PCG64 stream: the same seed gives the same road in any process).

Variance. The PSD's integral over the band is exact: ``variance`` = G_d(n0) n0^2
(1/n_min - 1/n_max) [m^2]. The realisation's mean square (over a long distance) is the discrete
sum ``realised_variance`` = sum_k G_d(n_k) dn, the midpoint rule of that integral; because
n^-2 is convex it is slightly smaller, by the relative amount ~ dn^2 / (12 n_min^2) (8e-4 for
the default band and N = 2000).

Evaluation. ``height``/``slope``/``curvature`` use the exact factorisation
exp(i 2 pi n_k X) = exp(i 2 pi n_0 X) exp(i 2 pi dn B a X) exp(i 2 pi dn b X), k = a B + b,
B = ceil(sqrt(N)): about 2 sqrt(N) complex exponentials and a small matrix product per
position instead of N cosines (~15-20 us for X of shape (2,) with N = 2000, against ~50 us for
the direct sum); it equals the direct sum to rounding (~1e-13 relative).

Length. Frequencies are spaced by dn, so the components are orthogonal over
``repeat_length`` = 1/dn [m] (201 m by default), and U(X + 1/dn) is U(X) with every phase
shifted by the same angle 2 pi (n_min / dn + 1/2) (an exact repeat when n_min / dn + 1/2 is an
integer): keep runs shorter than 1/dn or raise ``n_harmonics``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._checks import check_size
from ..errors import InputError, ParameterError
from ._validate import fmt, integer, positions, positive
from .base import Road

__all__ = ["ISO8608Road", "ISO8608_CLASSES", "ISO8608_N0", "MAX_HARMONICS"]

#: Reference spatial frequency n0 [cycles/m] of ISO 8608.
ISO8608_N0 = 0.1

#: Class geometric means G_d(n0) [m^3] (ISO 8608, waviness w = 2).
ISO8608_CLASSES = {c: v * 1e-6 for c, v in zip("ABCDEFGH", (16.0, 64.0, 256.0, 1024.0, 4096.0,
                                                           16384.0, 65536.0, 262144.0))}

#: Default number of harmonics: dn = 0.005 cycles/m over the default band.
DEFAULT_N_HARMONICS = 2000
#: Default limit on ``n_harmonics`` (``max_harmonics``): more must be asked for explicitly.
MAX_HARMONICS = 100_000
#: Peak memory per harmonic while a road is built (its arrays and the factorised
#: coefficients, measured with tracemalloc) [bytes].
BYTES_PER_HARMONIC = 180

# the evaluations kept by ISO8608Road._eval: the last _RECENT_CALLS calls of at most
# _RECENT_MAX_SIZE positions (a simulation's wheels ask for the same positions again)
_RECENT_CALLS = 4
_RECENT_MAX_SIZE = 8

#: The largest matrix product m k n that :func:`serial_product` hands to BLAS at once (16 rows
#: of the default road's 45 x 90 coefficients): numpy's OpenBLAS was seen to thread the
#: products of a few hundred rows (m k n ~ 1.2e6) and to keep small ones on the calling thread.
SERIAL_MNK = 65536

# complex exponentials per chunk of a vectorised evaluation (~32 MB of work arrays)
_CHUNK_ELEMENTS = 2_000_000


def _prepare(n, dn, A, phi):
    """The factorised evaluation of sum_k Re[C_k exp(i 2 pi n_k X)]: with B = ceil(sqrt(N))
    and k = a B + b (0 <= b < B), exp(i 2 pi n_k X) = exp(i 2 pi n_0 X) exp(i 2 pi dn B a X)
    exp(i 2 pi dn b X), so the sum is za^T C zb: about 2 sqrt(N) complex exponentials per
    position and a matrix product instead of N cosines (equal to the direct sum to rounding).
    Returns (B, i [2 pi dn b | 2 pi (dn B a + n_0)], {which: [C_which...] (B, q Na)}), with
    C_h, C_s, C_c the coefficients of height, slope and curvature as (B, Na) matrices."""
    N = n.size
    B = math.isqrt(N - 1) + 1  # ceil(sqrt(N)) for N >= 1
    Na = -(-N // B)
    w = 2.0 * np.pi * n
    c = A * np.exp(1j * phi)
    cols = {}
    for key, coef in (("h", c), ("s", 1j * w * c), ("c", -(w * w) * c)):
        padded = np.zeros(Na * B, dtype=complex)
        padded[:N] = coef
        cols[key] = padded.reshape(Na, B).T
    mats = {}
    for which in (("h", "s"), ("c",)):
        mat = np.ascontiguousarray(np.concatenate([cols[k] for k in which], axis=1))
        mat.setflags(write=False)
        mats[which] = mat
    # i (2 pi dn b | 2 pi dn B a + 2 pi n_0): x times this, exponentiated, is [zb | za]
    iw = 1j * np.concatenate([2.0 * np.pi * dn * np.arange(B),
                              2.0 * np.pi * (dn * B * np.arange(Na) + float(n[0]))])
    iw.setflags(write=False)
    return (B, iw, mats)


def _combine(x, B, iw, mats, which):
    """The sums for the 1-D positions x [m]: one complex exponential matrix
    [zb | za] = exp(i x (2 pi dn b | 2 pi dn B a + 2 pi n_0)), then Re sum_a za (zb @ C) for
    the coefficient matrices C of ``which`` side by side (one matrix product)."""
    m = x.size
    if m == 1:  # one position through the same matrix-matrix product as many (bitwise equal)
        x = np.concatenate([x, x])
    e = np.exp(np.multiply.outer(x, iw))
    zb, za = e[:, :B], e[:, B:]
    P = serial_product(zb, mats[which]).reshape(x.size, len(which), za.shape[1])
    out = (P * za[:, None, :]).sum(axis=2).real
    return [out[:m, j] for j in range(len(which))]


def serial_product(z: np.ndarray, mat: np.ndarray) -> np.ndarray:
    """z @ mat (z (m, k), mat (k, n)) in blocks of rows small enough that a threaded BLAS
    (numpy's OpenBLAS) computes each on the calling thread (m k n <= :data:`SERIAL_MNK`).

    A threaded product wakes the BLAS threads, which then spin for a while: on the shared
    cores a simulation on this road spent 2-10x its CPU time so (the threaded products were
    those of its sampled heights at a few hundred positions). Each row of the product is the same dot products either way (the
    rows do not depend on the block they are in: the values are bit for bit those of one
    product)."""
    m, k = z.shape
    rows = max(2, SERIAL_MNK // max(1, k * mat.shape[1]))
    if m <= rows:
        return z @ mat
    out = np.empty((m, mat.shape[1]), dtype=np.result_type(z, mat))
    for i in range(0, m, rows):
        np.matmul(z[i:i + rows], mat, out=out[i:i + rows])
    return out


class _DefaultClass(str):
    """The default road class "C", told apart from a class the caller gave explicitly."""


_DEFAULT_CLASS = _DefaultClass("C")


@dataclass(frozen=True)
class ISO8608Road(Road):
    """A seeded ISO 8608 random road (see the module docstring for the exact construction).

    Args:
        road_class: ISO 8608 class "A" .. "H" (lower case accepted), giving G_d(n0) from
            :data:`ISO8608_CLASSES`; default "C". Must be None (or left at its default) when
            ``Gd0`` is given.
        seed: integer >= 0 (int or numpy integer, not bool) seeding the phases.
        n_min, n_max: band [cycles/m], 0 < n_min < n_max, finite. Default 0.05-10 cycles/m
            (wavelengths 20 m down to 0.1 m: the paper's 0.3 m road is n = 3.3 cycles/m).
        n_harmonics: number N of harmonics (int >= 1), default 2000.
        Gd0: G_d(n0) [m^3] (> 0, finite) for a roughness between classes; then
            ``road_class`` is stored as None.
        max_harmonics: refuse more than this many harmonics before any is allocated (default
            :data:`MAX_HARMONICS`; the message gives the memory estimate). Not part of the
            road's identity (equality, hash); ``to_dict`` keeps it when it is not the default.

    Attributes (besides the arguments): ``Gd_n0`` [m^3], ``band`` (n_min, n_max)
    [cycles/m], ``dn`` [cycles/m], ``frequencies`` n_k [cycles/m], ``amplitudes``
    sqrt(2 G_d(n_k) dn) [m], ``phases`` phi_k [rad], ``variance`` and ``realised_variance``
    [m^2], ``rms`` [m], ``repeat_length`` 1/dn [m]; method ``psd(n)`` [m^3].

    >>> r = ISO8608Road("C", seed=3)
    >>> round(r.rms * 1000, 2)   # [mm]
    7.14
    """

    road_class: str | None = _DEFAULT_CLASS
    seed: int = 0
    n_min: float = 0.05
    n_max: float = 10.0
    n_harmonics: int = DEFAULT_N_HARMONICS
    Gd0: float | None = None
    max_harmonics: int = field(default=MAX_HARMONICS, compare=False, repr=False)

    kind = "iso8608"

    def __post_init__(self) -> None:
        cls = self.road_class
        if self.Gd0 is not None:
            if cls is not None and type(cls) is not _DefaultClass:
                raise ParameterError(
                    f"road_class = {cls!r} and Gd0 = {self.Gd0!r} [m^3] were both given: give "
                    f"one (road_class one of A-H, or Gd0 > 0 with road_class=None)")
            gd0 = positive("Gd0", self.Gd0, "m^3")
            cls = None
        else:
            if not isinstance(cls, str) or cls.upper() not in ISO8608_CLASSES:
                raise ParameterError(
                    f"road_class = {cls!r} is invalid: must be one of "
                    f"{', '.join(ISO8608_CLASSES)} (or give Gd0 [m^3])")
            cls = str(cls).upper()
            gd0 = ISO8608_CLASSES[cls]
        seed = integer("seed", self.seed, 0)
        n_min = positive("n_min", self.n_min, "cycles/m")
        n_max = positive("n_max", self.n_max, "cycles/m")
        if not n_min < n_max:
            raise ParameterError(f"n_min = {n_min!r} must be < n_max = {n_max!r} [cycles/m]")
        N = integer("n_harmonics", self.n_harmonics, 1)
        check_size(N, integer("max_harmonics", self.max_harmonics, 1), "harmonics",
                   limit_name="max_harmonics", cli="iso8608:...:max_harmonics=N",
                   subject="the ISO 8608 road", detail=f"n_harmonics = {N}",
                   bytes_each=BYTES_PER_HARMONIC)
        gd0_field = None if self.Gd0 is None else gd0
        for name, val in (("road_class", cls), ("seed", seed), ("n_min", n_min),
                          ("n_max", n_max), ("n_harmonics", N), ("Gd0", gd0_field)):
            object.__setattr__(self, name, val)
        dn = (n_max - n_min) / N
        n = n_min + (np.arange(N) + 0.5) * dn
        A = np.sqrt(2.0 * gd0 * (n / ISO8608_N0) ** -2.0 * dn)
        phi = 2.0 * np.pi * np.random.default_rng(seed).random(N)
        for name, val in (("_gd0", gd0), ("_dn", dn), ("_n", n), ("_A", A), ("_phi", phi)):
            if isinstance(val, np.ndarray):
                val.setflags(write=False)
            object.__setattr__(self, name, val)
        object.__setattr__(self, "_fact", _prepare(n, dn, A, phi))
        object.__setattr__(self, "_recent", ())  # ((key, values), ...) of :meth:`_eval`

    def __reduce__(self):
        # pickle the arguments only; the arrays are rebuilt (same seed, same numbers)
        return (type(self), (self.road_class, self.seed, self.n_min, self.n_max,
                             self.n_harmonics, self.Gd0, self.max_harmonics))

    # -- spectrum ------------------------------------------------------------------------
    @property
    def Gd_n0(self) -> float:
        """G_d(n0) [m^3] at n0 = 0.1 cycles/m (the class value or ``Gd0``)."""
        return self._gd0

    @property
    def band(self) -> tuple[float, float]:
        """(n_min, n_max) [cycles/m]."""
        return (self.n_min, self.n_max)

    @property
    def dn(self) -> float:
        """Grid spacing (n_max - n_min) / n_harmonics [cycles/m]."""
        return self._dn

    @property
    def frequencies(self) -> np.ndarray:
        """n_k = n_min + (k + 1/2) dn [cycles/m] (read-only array)."""
        return self._n

    @property
    def amplitudes(self) -> np.ndarray:
        """sqrt(2 G_d(n_k) dn) [m] (read-only array)."""
        return self._A

    @property
    def phases(self) -> np.ndarray:
        """phi_k [rad] in [0, 2 pi) (read-only array)."""
        return self._phi

    def psd(self, n):
        """One-sided displacement PSD G_d(n) [m^3] at spatial frequencies n [cycles/m]
        (vectorised): G_d(n0) (n / n0)^-2 inside the band [n_min, n_max], 0 outside."""
        try:
            n = np.asarray(n, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"n must be spatial frequencies [cycles/m] (numbers), got {n!r}") \
                from None
        if not np.all(np.isfinite(n)):
            raise InputError(f"n must be finite spatial frequencies [cycles/m], got {n.tolist()}")
        inside = (n >= self.n_min) & (n <= self.n_max)
        safe = np.where(inside, n, ISO8608_N0)
        return np.where(inside, self._gd0 * (safe / ISO8608_N0) ** -2.0, 0.0)

    @property
    def variance(self) -> float:
        """Integral of G_d over the band [m^2]: G_d(n0) n0^2 (1/n_min - 1/n_max)."""
        return self._gd0 * ISO8608_N0 ** 2 * (1.0 / self.n_min - 1.0 / self.n_max)

    @property
    def realised_variance(self) -> float:
        """Mean square of the realisation [m^2]: sum_k G_d(n_k) dn = sum_k amplitude_k^2 / 2
        (the midpoint rule of ``variance``, smaller by ~ dn^2 / (12 n_min^2) relative)."""
        return float(0.5 * np.sum(self._A ** 2))

    @property
    def rms(self) -> float:
        """sqrt(variance) [m]."""
        return math.sqrt(self.variance)

    @property
    def repeat_length(self) -> float:
        """1/dn [m]: the components are orthogonal over this length, and U(X + 1/dn) is U(X)
        with all phases shifted by 2 pi (n_min / dn + 1/2)."""
        return 1.0 / self._dn

    # -- profile -------------------------------------------------------------------------
    def _eval(self, X, which):
        """Re[sum_k C_k exp(i 2 pi n_k X)] for the coefficient sets ``which``: ("h", "s")
        (height and slope, always together, so that ``height``, ``slope`` and
        ``height_slope`` agree bit for bit) or ("c",), by the factorisation of
        :func:`_prepare`. The values of the last :data:`_RECENT_CALLS` calls at a few
        positions are kept (a simulation asks for the same wheel positions again: about half
        of its calls) and given back bit for bit."""
        X = positions(X)
        small = X.size <= _RECENT_MAX_SIZE
        if small:  # a few positions: the values of a recent call at the same positions
            key = (which, X.shape, X.tobytes())
            for k, values in self._recent:
                if k == key:
                    return [v.copy() for v in values]
        outs = self._sums(X, which)
        if small:  # kept read-only; callers get copies. One assignment (thread-safe reads)
            for o in outs:
                o.setflags(write=False)
            object.__setattr__(self, "_recent",
                               ((key, outs),) + self._recent[:_RECENT_CALLS - 1])
            return [o.copy() for o in outs]
        return outs

    def _sums(self, X, which):
        """The sums of :meth:`_eval` at the checked positions X (any shape), in chunks."""
        B, iw, mats = self._fact
        flat = X.reshape(-1)
        m = flat.size
        step = max(1, _CHUNK_ELEMENTS // iw.size)
        if m <= step:
            return [o.reshape(X.shape) for o in _combine(flat, B, iw, mats, which)]
        outs = [np.empty(m) for _ in which]
        for i in range(0, m, step):
            for out, part in zip(outs, _combine(flat[i:i + step], B, iw, mats, which)):
                out[i:i + step] = part
        return [o.reshape(X.shape) for o in outs]

    def height(self, X):
        """U(X) [m] at X [m] in {S}: sum_k A_k cos(2 pi n_k X + phi_k)."""
        return self._eval(X, ("h", "s"))[0]

    def slope(self, X):
        """dU/dX [m/m] at X [m] in {S}: -sum_k A_k 2 pi n_k sin(2 pi n_k X + phi_k)."""
        return self._eval(X, ("h", "s"))[1]

    def curvature(self, X):
        """d^2U/dX^2 [1/m] at X [m] in {S}: -sum_k A_k (2 pi n_k)^2 cos(2 pi n_k X + phi_k)."""
        return self._eval(X, ("c",))[0]

    def height_slope(self, X):
        """(U(X) [m], dU/dX [m/m]) at X [m] in {S} from one set of exponentials (cheaper than
        ``height`` then ``slope``)."""
        h, s = self._eval(X, ("h", "s"))
        return h, s

    def excitation(self, v: float):
        """(v n_max [Hz], how, advice) at the speed ``v`` [m/s]: the band's upper edge.

        Args:
            v: the forward speed [m/s] (>= 0).
        """
        return (v * self.n_max, f"v n_max = {v:g} m/s x {self.n_max:g} cycles/m",
                "a lower n_max (iso8608:...:n_max=<cycles/m>)")

    def describe(self) -> str:
        """E.g. 'ISO 8608 class C road (G_d(0.1 cycles/m) = 0.000256 m^3, w = 2), band
        0.05-10 cycles/m, 2000 harmonics, seed 0, rms 0.00714 m'."""
        what = f"class {self.road_class} road" if self.road_class else "road"
        return (f"ISO 8608 {what} (G_d({fmt(ISO8608_N0)} cycles/m) = {fmt(self._gd0)} m^3, "
                f"w = 2), band {fmt(self.n_min)}-{fmt(self.n_max)} cycles/m, "
                f"{self.n_harmonics} harmonics, seed {self.seed}, rms {fmt(self.rms)} m")

    def to_dict(self) -> dict:
        """{"type": "iso8608", "road_class", "seed", "n_min", "n_max", "n_harmonics", "Gd0"}
        (and "max_harmonics" when it is not the default)."""
        d = {"type": self.kind, "road_class": self.road_class, "seed": self.seed,
             "n_min": self.n_min, "n_max": self.n_max, "n_harmonics": self.n_harmonics,
             "Gd0": self.Gd0}
        if self.max_harmonics != MAX_HARMONICS:
            d["max_harmonics"] = self.max_harmonics
        return d
