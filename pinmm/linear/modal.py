"""Vibration modes of a 4x4 state matrix (y, psi, dy, dpsi): frequencies, damping ratios,
shapes and critical speeds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..results import make_axes

__all__ = ["Modes"]


def _matchings(items: list) -> list:
    """Every way of splitting ``items`` (even count) into pairs: the first with each of the
    others in turn, then the rest recursively (for a, b, c, d: (a b)(c d), (a c)(b d),
    (a d)(b c))."""
    if not items:
        return [[]]
    first, rest = items[0], items[1:]
    out = []
    for k, other in enumerate(rest):
        for tail in _matchings(rest[:k] + rest[k + 1:]):
            out.append([(first, other)] + tail)
    return out


def _pair_real(real: list, vec: np.ndarray) -> list:
    """Pair real eigenvalues (indices sorted by |lambda|) so that the two members of each pair
    have the most parallel (y, psi) eigenvector parts (private; an even count: 2, 4 for the
    paper's arm under a controller, up to 6 for a 3-joint arm's)."""
    if len(real) < 2:
        return []
    if len(real) == 2:
        return [(real[0], real[1])]
    shape = {i: vec[:2, i] / max(np.linalg.norm(vec[:2, i]), 1e-300) for i in real}
    options = _matchings(real[:len(real) - len(real) % 2])
    score = [sum(abs(np.vdot(shape[i], shape[j])) for i, j in opt) for opt in options]
    return list(options[int(np.argmax(score))])


@dataclass
class Modes:
    """Vibration modes of a linear model (eigen-analysis of A).

    Each mode is a pair of eigenvalues of A. For a complex-conjugate pair lambda, conj(lambda)
    (an underdamped mode):

    * ``natural_frequencies`` = |lambda| / 2 pi [Hz] (the undamped natural frequency),
    * ``damped_frequencies`` = |Im lambda| / 2 pi [Hz],
    * ``damping_ratios`` = -Re lambda / |lambda|.

    For a real pair lambda1, lambda2 < 0 (an overdamped mode) the pair is read as
    s^2 + 2 zeta omega s + omega^2 = (s - lambda1)(s - lambda2): natural frequency
    sqrt(lambda1 lambda2) / 2 pi, damped frequency 0, damping ratio
    -(lambda1 + lambda2) / (2 sqrt(lambda1 lambda2)) >= 1 -- the same f_n and zeta as the
    underdamped formulas applied to the mode's characteristic polynomial. Real eigenvalues are
    paired so that the members of each pair have the most parallel (y, psi) eigenvector parts
    (exact for decoupled heave and pitch). Modes are sorted by ascending natural frequency.

    Attributes:
        eigenvalues: (n_modes, 2) complex [1/s], the pair of each mode (upper half-plane
            member first).
        natural_frequencies, damped_frequencies: (n_modes,) [Hz].
        damping_ratios: (n_modes,) [-].
        shapes: (2, n_modes) complex: the (y [m], psi [rad]) part of each mode's eigenvector
            (of the first eigenvalue of the pair: Im > 0, or the smaller |lambda| of a real
            pair), scaled to unit 2-norm with its largest
            entry real and positive.
        dominant: per mode the coordinate (``coordinates``: "heave", "pitch", ...) with the
            largest share of the mode's kinetic energy (``energy_shares``).
        energy_shares: (n_modes, m) [-]: each coordinate's share of the mode's kinetic
            energy, Re(conj(v_j) (M v)_j) / (v^H M v) for the velocity part v of the
            eigenvector and the full mass matrix M of the coordinates (cross terms split
            evenly between the two coordinates; each row sums to 1, a share may be < 0).
        coordinates: the m coordinate labels of ``energy_shares``.
        critical_speeds: natural frequency times the road wavelength [m/s]: the travel speed
            at which the road excites the mode (v = f lambda).
        wavelength: the road wavelength used [m].
        label: what was analysed, e.g. "vehicle alone".
    """

    eigenvalues: np.ndarray
    natural_frequencies: np.ndarray
    damped_frequencies: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray
    dominant: tuple
    critical_speeds: np.ndarray
    wavelength: float
    label: str = ""
    energy_shares: np.ndarray | None = None
    coordinates: tuple = ("heave", "pitch")

    @classmethod
    def from_matrix(cls, A, wavelength: float, label: str = "",
                    mass=(1.0, 1.0), names=("heave", "pitch")) -> "Modes":
        """Modes of the state matrix A of a mechanical system with coordinates and their rates:
        4x4 (state y, psi, dy, dpsi [m, rad, m/s, rad/s]) or (4 + 2 n) square (y, psi,
        theta_1 .. theta_n and their rates: an arm of n joints under a controller).

        Args:
            A: the (2m, 2m) state matrix [1/s, 1/s^2 blocks].
            wavelength: the road wavelength [m] for the critical speeds [m/s].
            label: what was analysed.
            mass: the (m, m) mass matrix of the coordinates [kg, kg m, kg m^2] (the kinetic
                energy is 0.5 qd^T M qd), or its m diagonal entries (e.g. m_B [kg], I_G
                [kg m^2] of the vehicle alone), for ``energy_shares`` and ``dominant``.
            names: the m labels of the coordinates ("heave", "pitch", ...)."""
        try:
            A = np.asarray(A, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"A must be a square real matrix, got {A!r}") from None
        m = A.shape[0] // 2 if A.ndim == 2 else 0
        if A.ndim != 2 or A.shape[0] != A.shape[1] or m < 2 or A.shape[0] != 2 * m \
                or not np.all(np.isfinite(A)):
            raise InputError(f"A must be a finite (2m, 2m) state matrix (coordinates, then "
                             f"rates; 4x4: y, psi, dy, dpsi), got shape {A.shape}")
        M = np.asarray(mass, dtype=float)
        M = np.diag(M) if M.ndim == 1 else M
        if M.shape != (m, m) or len(names) != m or not np.all(np.isfinite(M)):
            raise InputError(f"mass must be a finite ({m}, {m}) mass matrix or its {m} "
                             f"diagonal entries, and names {m} labels (one per coordinate); "
                             f"got shape {np.shape(mass)} and {len(names)} names")
        lam, vec = np.linalg.eig(A)
        scale = max(1.0, float(np.max(np.abs(lam))))
        used = np.zeros(lam.size, dtype=bool)
        pairs = []
        for i in np.argsort(-lam.imag):
            if used[i] or lam[i].imag <= 1e-12 * scale:
                continue
            # its conjugate
            cand = [j for j in range(lam.size) if not used[j] and j != i]
            j = min(cand, key=lambda j: abs(lam[j] - np.conj(lam[i])))
            used[i] = used[j] = True
            pairs.append((i, j))
        real = [int(i) for i in np.argsort(np.abs(lam)) if not used[i]]
        pairs += _pair_real(real, vec)
        nat, damped, zeta, eig, shp, shares = [], [], [], [], [], []
        for i, j in pairs:
            l1, l2 = lam[i], lam[j]
            if abs(l1.imag) > 1e-12 * scale:
                wn = abs(l1)
                wd = abs(l1.imag)
                z = -l1.real / wn
            else:
                prod = (l1 * l2).real
                wn = math.sqrt(prod) if prod > 0 else math.nan
                wd = 0.0
                z = -(l1 + l2).real / (2 * wn) if wn > 0 else math.nan
            vel = vec[m:, i]                       # the rates' part of the eigenvector
            Mv = M @ vel
            shares.append(np.real(np.conj(vel) * Mv) / np.real(np.vdot(vel, Mv)))
            s = vec[:2, i].copy()
            s = s / np.linalg.norm(s)
            k = int(np.argmax(np.abs(s)))
            s = s * np.exp(-1j * np.angle(s[k]))
            nat.append(wn / (2 * math.pi))
            damped.append(wd / (2 * math.pi))
            zeta.append(z)
            eig.append([l1, l2])
            shp.append(s)
        order = np.argsort(nat)
        shares = np.array(shares, dtype=float).reshape(len(pairs), m)[order]
        nat = np.array(nat)[order]
        return cls(eigenvalues=np.array(eig, dtype=complex)[order],
                   natural_frequencies=nat,
                   damped_frequencies=np.array(damped)[order],
                   damping_ratios=np.array(zeta)[order],
                   shapes=np.array(shp, dtype=complex)[order].T,
                   dominant=tuple(names[int(np.argmax(sh))] for sh in shares),
                   critical_speeds=nat * wavelength, wavelength=float(wavelength), label=label,
                   energy_shares=shares, coordinates=tuple(names))

    def table(self) -> str:
        """A text table: one row per mode (f_n, f_d [Hz], zeta [-], v_crit [m/s], shape
        (y [m], psi [rad]))."""
        head = (f"{self.label or 'modes'} (road wavelength {self.wavelength:g} m)\n"
                f"{'mode':>4} {'dominant':>8} {'f_n [Hz]':>10} {'f_d [Hz]':>10} "
                f"{'zeta [-]':>9} {'v_crit [m/s]':>13} {'shape (y [m], psi [rad])':>30}")
        rows = [head]
        for k in range(self.natural_frequencies.size):
            s = self.shapes[:, k]
            rows.append(f"{k + 1:>4} {self.dominant[k]:>8} {self.natural_frequencies[k]:>10.4f} "
                        f"{self.damped_frequencies[k]:>10.4f} {self.damping_ratios[k]:>9.4f} "
                        f"{self.critical_speeds[k]:>13.4f}   ({s[0]:.3f}, {s[1]:.3f})")
        return "\n".join(rows)

    def __repr__(self) -> str:
        return self.table()

    def to_dict(self) -> dict:
        """JSON-serialisable dict (complex numbers as [re, im]): wavelength [m], frequencies
        [Hz], damping ratios [-], critical speeds [m/s], eigenvalues [1/s], shapes (y [m],
        psi [rad])."""
        c = lambda z: [float(np.real(z)), float(np.imag(z))]  # noqa: E731
        return {"label": self.label, "wavelength": self.wavelength,
                "natural_frequencies_Hz": self.natural_frequencies.tolist(),
                "damped_frequencies_Hz": self.damped_frequencies.tolist(),
                "damping_ratios": self.damping_ratios.tolist(),
                "critical_speeds_m_per_s": self.critical_speeds.tolist(),
                "dominant": list(self.dominant), "coordinates": list(self.coordinates),
                "energy_shares": (None if self.energy_shares is None
                                  else self.energy_shares.tolist()),
                "eigenvalues": [[c(z) for z in pair] for pair in self.eigenvalues],
                "shapes": [[c(z) for z in self.shapes[:, k]]
                           for k in range(self.shapes.shape[1])]}

    def plot(self, axes=None):
        """Bar chart of the mode shapes: for each mode, |y| [m] and |psi| [rad] of its unit
        2-norm (y, psi) shape (``shapes``), the mode labelled with its natural frequency f_n
        [Hz], damping ratio zeta [-] and dominant coordinate.

        Args:
            axes: a matplotlib Axes to draw on (default a new figure).

        Returns:
            The Axes. Drawing needs no display (works with the Agg backend).
        """
        ax = make_axes(axes, 1)[0]
        n = self.natural_frequencies.size
        k = np.arange(n)
        w = 0.38
        ax.bar(k - w / 2, np.abs(self.shapes[0]), w, label="|y| [m]")
        ax.bar(k + w / 2, np.abs(self.shapes[1]), w, label="|psi| [rad]")
        ax.set_xticks(k)
        ax.set_xticklabels([f"mode {i + 1} ({self.dominant[i]})\n"
                            f"f_n = {self.natural_frequencies[i]:.3f} Hz\n"
                            f"zeta = {self.damping_ratios[i]:.3f}" for i in range(n)])
        ax.set_ylabel("|shape component| (y [m], psi [rad]), unit 2-norm")
        ax.set_ylim(0.0, 1.08)
        ax.set_title(self.label or "modes")
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(loc="best")
        return ax


