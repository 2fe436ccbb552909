"""Recompute the numbers of docs/errata.md: printed vs corrected vs Pinocchio.

For every equation of :mod:`pinmm.paper`, evaluate the printed formula, the corrected formula
and Pinocchio (through :class:`pinmm.MobileManipulator`) at N random states with the Table I
parameters, and print a Markdown table of

* max |printed - corrected| (in the equation's unit),
* the normwise relative error max |printed - corrected| / max |corrected|,
* the RMS relative error rms(printed - corrected) / rms(corrected),
* max |corrected - Pinocchio| (shows that the corrected formula is the model).

Random states (seed 2001, uniform): x in [-2, 2] m, y in [-0.1, 0.1] m, psi in [-0.5, 0.5] rad,
theta1, theta2 in [-pi, pi] rad, all rates in [-2, 2] (m/s or rad/s), all accelerations in
[-5, 5] (m/s^2 or rad/s^2) except ddx = 0 (the paper's constant forward speed). Road inputs
from the Table I harmonic road; line parameters alpha in [-1, 1], beta in [0, 2] m, t in
[0, 10] s for Eqs. (24)-(25).

Usage: python benchmarks/errata_table.py [N]   (default N = 5000)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

try:
    import pinmm
except ImportError:  # run from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    import pinmm
from pinmm import paper as P

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from pinocchio_reference import CraigReference  # noqa: E402

LOCAL = pin.ReferenceFrame.LOCAL


class PinRef(CraigReference):
    """Pinocchio reference values for one parameter set (tests/pinocchio_reference.py)."""

    def values(self, q, qd, qdd, alpha, beta, t):
        """All reference quantities of the errata table at one state."""
        p, mm = self.p, self.mm
        acc = self.accelerations(q, qd, qdd)
        fx, fy, tau1 = mm.interaction_wrench(q, qd, qdd)
        ID = mm.inverse_dynamics(q, qd, qdd)
        F1, F2 = mm.suspension_forces(q, qd)
        c1, s1 = np.cos(q[3]), np.sin(q[3])
        ee = mm.end_effector(q)
        psi, f = q[2], ID[0]
        return {
            "7": acc["0"], "A4": acc["1"], "A8": p.m1 * acc["c1"], "A13": acc["2"],
            "A15": acc["c2"], "A20": ID[4], "A22": np.array([c1 * fx + s1 * fy,
                                                             -s1 * fx + c1 * fy, 0.0]),
            "A24": tau1, "9": ID[3], "11": fx, "12": fy, "14": f,
            "16": F1 + F2 - ID[1],
            "18": -p.b * np.cos(psi) * F1 + (p.a - p.b) * np.cos(psi) * F2
            + f * p.b * np.sin(psi) - ID[2],
            "20": ee[0], "21": ee[1], "24": ee[1] - alpha * ee[0] - beta,
            "25": ee[0] - p.v_f * t * np.cos(np.arctan(alpha)),
        }


def paper_values(p, q, qd, qdd, alpha, beta, t, printed, ref):
    """The same quantities from pinmm.paper (printed if ``printed`` else corrected). The
    vehicle equations use the Pinocchio interaction wrench/traction as inputs (``ref``), so
    that each row measures its own equation only."""
    x, y, psi, t1, t2 = q
    dx, dy, dpsi, dt1, dt2 = qd
    ddx, ddy, ddpsi, ddt1, ddt2 = qdd
    s = "_printed" if printed else ""
    fn = {name: getattr(P, f"eq{name}{s}") for name in
          ("7", "A4", "A8", "A13", "A15", "A20", "A22", "9", "11", "12", "14", "16", "18",
           "20", "21", "24", "25")}
    U = P.road_inputs(p, x, dx)
    fx, fy, tau1, f = ref["11"], ref["12"], ref["9"], ref["14"]
    out = {
        "7": fn["7"](p, psi, dpsi, ddy, ddpsi),
        "A4": fn["A4"](p, psi, t1, dpsi, ddy, ddpsi),
        "A8": fn["A8"](p, psi, t1, dpsi, dt1, ddy, ddpsi, ddt1),
        "A13": fn["A13"](p, psi, t1, t2, dpsi, dt1, ddy, ddpsi, ddt1),
        "A15": fn["A15"](p, psi, t1, t2, dpsi, dt1, dt2, ddy, ddpsi, ddt1, ddt2),
        "A20": fn["A20"](p, psi, t1, t2, dpsi, dt1, ddy, ddpsi, ddt1, ddt2),
        "A22": fn["A22"](p, psi, t1, t2, dpsi, dt1, dt2, ddy, ddpsi, ddt1, ddt2),
        "9": fn["9"](p, psi, t1, t2, dpsi, dt1, dt2, ddy, ddpsi, ddt1, ddt2),
        "11": fn["11"](p, psi, t1, t2, dpsi, dt1, dt2, ddy, ddpsi, ddt1, ddt2),
        "12": fn["12"](p, psi, t1, t2, dpsi, dt1, dt2, ddy, ddpsi, ddt1, ddt2),
        "14": fn["14"](p, psi, fx, fy),
        "16": fn["16"](p, y, psi, dy, dpsi, ddy, fx, fy, *U),
        "18": fn["18"](p, y, psi, dy, dpsi, ddpsi, fx, fy, tau1, f, *U),
        "20": fn["20"](p, x, psi, t1, t2),
        "21": fn["21"](p, y, psi, t1, t2),
        "24": fn["24"](p, x, y, psi, t1, t2, alpha, beta),
        "25": fn["25"](p, x, psi, t1, t2, t, alpha),
    }
    # the print is missing; the corrected recursion is compared with Pinocchio only.
    out["A24"] = (np.nan if printed else
                  P.eqA24(p, psi, t1, t2, dpsi, dt1, dt2, ddy, ddpsi, ddt1, ddt2))
    if printed:  # OCR-literal readings, for the OCR section of the errata
        out["11 (OCR literal)"] = P.eq11_printed(p, psi, t1, t2, dpsi, dt1, dt2, ddy, ddpsi,
                                                 ddt1, ddt2, ocr_literal=True)
        out["20 (OCR literal)"] = P.eq20_printed(p, x, psi, t1, t2, ocr_literal=True)
        out["25 (OCR literal)"] = P.eq25_printed(p, x, psi, t1, t2, t, alpha, ocr_literal=True)
    return out


UNITS = {"7": "m/s^2", "A4": "m/s^2", "A8": "N", "A13": "m/s^2", "A15": "m/s^2", "A20": "N m",
         "A22": "N", "A24": "N m", "9": "N m", "11": "N", "12": "N", "14": "N", "16": "N",
         "18": "N m", "20": "m", "21": "m", "24": "m", "25": "m"}


def main(n: int = 5000, seed: int = 2001) -> str:
    p = pinmm.Params()
    ref_model = PinRef(p)
    rng = np.random.default_rng(seed)
    rows: dict[str, dict[str, list]] = {}
    for _ in range(n):
        q = np.array([rng.uniform(-2, 2), rng.uniform(-0.1, 0.1), rng.uniform(-0.5, 0.5),
                      rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi)])
        qd = rng.uniform(-2, 2, 5)
        qdd = rng.uniform(-5, 5, 5)
        qdd[0] = 0.0
        alpha, beta, t = rng.uniform(-1, 1), rng.uniform(0, 2), rng.uniform(0, 10)
        ref = ref_model.values(q, qd, qdd, alpha, beta, t)
        pr = paper_values(p, q, qd, qdd, alpha, beta, t, True, ref)
        co = paper_values(p, q, qd, qdd, alpha, beta, t, False, ref)
        for key, val in pr.items():
            base = key.split(" ")[0]
            r = rows.setdefault(key, {"pr": [], "co": [], "pin": []})
            r["pr"].append(np.atleast_1d(val)[:2])
            r["co"].append(np.atleast_1d(co[base])[:2])
            r["pin"].append(np.atleast_1d(ref[base])[:2])

    lines = [f"Table I parameters, {n} random states (seed {seed}); see the module docstring.",
             "",
             "| Eq. | unit | max abs(printed - corrected) | normwise rel. | RMS rel. "
             "| max abs(corrected - Pinocchio) |",
             "|---|---|---|---|---|---|"]
    for key, r in rows.items():
        pr, co, pn = (np.array(r[k], dtype=float) for k in ("pr", "co", "pin"))
        cols = np.isfinite(pr).all(axis=0)  # drop the uninterpretable (NaN) components
        pin_err = np.max(np.abs(co - pn))
        if not cols.any():
            lines.append(f"| ({key}) | {UNITS[key.split(' ')[0]]} | print missing | - | - "
                         f"| {pin_err:.1e} |")
            continue
        d = np.abs(pr[:, cols] - co[:, cols])
        ref = np.abs(co[:, cols])
        rms = np.sqrt(np.mean(d**2)) / np.sqrt(np.mean(ref**2))
        note = "" if cols.all() else " (x-row only)"
        lines.append(f"| ({key}){note} | {UNITS[key.split(' ')[0]]} | {d.max():.3g} "
                     f"| {d.max() / ref.max():.3g} | {rms:.3g} | {pin_err:.1e} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main(int(sys.argv[1]) if len(sys.argv) > 1 else 5000))
