"""The paper's claims (Section VI) and how each is judged against this model's numbers.

Each claim becomes a :class:`Claim` row: the paper's statement, our numbers in display units
(y in mm, angles in deg, frequencies in Hz, speeds in m/s, changes in %) and a verdict with the
tolerances of :data:`TOLERANCES`."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...params import Params
from .definitions import DISPLAY, NAMES, display
from .measures import change_percent
from .text import fmt, fmt_percent

__all__ = ["PAPER", "TOLERANCES", "TOL_FREQ", "TOL_PERCENT", "TOL_CROSS", "TOL_CROSS_PATTERN",
           "CLAIM_IDS", "Claim", "build_claims", "crossover_verdict"]

#: The paper's numbers (Section VI; MODEL.md "Analyses the paper reports").
PAPER = {
    "natural_frequencies": (1.592, 2.466),     # Hz
    "critical_speeds": (0.477, 0.740),         # m/s
    "ex1_change_percent": {"y": 65.0, "psi": 23.0, "theta1": 62.0, "theta2": 142.0},
    "crossover": {"y": 0.69, "psi": 0.33},     # m/s
}

#: Tolerances of the verdicts: relative for frequencies and speeds, relative to the paper's
#: value for percentage changes, absolute [m/s] for crossover speeds (the default grid step).
TOL_FREQ, TOL_PERCENT, TOL_CROSS = 0.005, 0.25, 0.05
#: A crossover of the paper's direction that misses the paper's speed by more than
#: TOL_CROSS but by at most this fraction [-] of it is "pattern yes"; farther off it is "no".
TOL_CROSS_PATTERN = 0.25
TOLERANCES = {"frequency": TOL_FREQ, "percent": TOL_PERCENT, "crossover_m_s": TOL_CROSS,
              "crossover_pattern": TOL_CROSS_PATTERN}

#: The claims, in the order of the table.
CLAIM_IDS = ("N-freq", "N-speed", "E1-y", "E1-psi", "E1-theta1", "E1-theta2", "E1-shift",
             "E2-y", "E2-psi", "E2-theta1", "E2-theta2", "S-y", "S-psi", "S-theta1",
             "S-theta2")


@dataclass
class Claim:
    """One row of the claims table: ``id`` (one of :data:`CLAIM_IDS`), the ``claim`` in
    words, the ``paper``'s statement, ``ours`` (this model's numbers in words), ``values``
    (the numbers shown in ``ours``, display units: mm, deg, Hz, m/s, %, in the order they
    appear, time-domain values first), the ``verdict`` and the ``figure`` file(s)."""

    id: str
    claim: str
    paper: str
    ours: str
    values: list
    verdict: str
    figure: str


def _crossings(cs) -> str:
    return ", ".join(f"{fmt(v)} m/s ({d})" for v, d in cs) if cs else "none in the swept range"


def _grid_crossings(cs, brackets, decimals: int) -> str:
    """Crossovers interpolated on a grid, rounded to its resolution (``decimals``) and given
    with the grid speeds around them."""
    if not cs:
        return "none in the swept range"
    return ", ".join(f"{v:.{decimals}f} m/s ({d}; between the grid speeds {fmt(b[0])} and "
                     f"{fmt(b[1])} m/s)" for (v, d), b in zip(cs, brackets))


def crossover_verdict(crossings, paper: float) -> str:
    """The verdict on a claimed crossover at ``paper`` [m/s] (with interaction higher
    below, lower above) for ``crossings`` [(speed [m/s], direction)]: "yes" for one crossing
    of that direction within :data:`TOL_CROSS` m/s of the paper's; "pattern yes" for one
    within :data:`TOL_CROSS_PATTERN` of the paper's speed (relative); else "no", saying
    why (the speed's ratio to the paper's, the opposite direction, no crossing, several)."""
    if not crossings:
        return "no: the curves do not cross"
    if len(crossings) > 1:
        return f"no: {len(crossings)} crossing(s), pattern differs"
    v, direction = crossings[0]
    if direction != "higher below":
        return "no: the opposite direction (lower below, higher above)"
    miss = abs(v - paper)
    if miss <= TOL_CROSS:
        return "yes"
    if miss <= TOL_CROSS_PATTERN * paper:
        return (f"pattern yes, crossover speed differs ({fmt(100 * abs(v - paper) / paper)} % "
                f"{'below' if v < paper else 'above'} the paper's)")
    return (f"no: the direction agrees, but the crossover lies at {fmt(v / paper, 3)} times "
            f"the paper's speed (more than {fmt(100 * TOL_CROSS_PATTERN)} % off)")


def _peaks(ps, largest, f, unit) -> str:
    """Interior peaks (speed [m/s], amplitude [SI]) in display units; without one, says so and
    where the curve is largest (an end of the range, which is not a peak)."""
    if ps:
        return ", ".join(f"{fmt(a * f)} {unit} at {fmt(v)} m/s" for v, a in ps)
    if largest is None:
        return "no interior peak in the range"
    return (f"no interior peak in the range (largest sample {fmt(largest[1] * f)} {unit} at "
            f"{fmt(largest[0])} m/s)")


def build_claims(params: Params, numbers: dict, lin_modes) -> list[Claim]:
    """The rows of the claims table for ``params``, from
    :func:`pinmm.apps.report.numbers.compute_numbers`'s ``numbers`` and ``lin_modes`` = (natural
    frequencies [Hz], critical speeds [m/s]) of
    :mod:`pinmm.linear` for the vehicle alone (None, None when unavailable): one row per
    claim of :data:`CLAIM_IDS`, with the verdict of :data:`TOLERANCES`."""
    rows: list[Claim] = []
    fn, vc = numbers["natural_frequencies_hz"], numbers["critical_speeds_m_s"]
    lin_f, lin_v = lin_modes

    def pair_claim(cid, claim, paper_text, paper, ours, lin, unit, note=""):
        """A claim about the two vehicle-alone values (ours, and the linear modes' if any)."""
        text = f"{fmt(ours[0])}, {fmt(ours[1])} {unit}{note}"
        vals = list(ours)
        if lin:
            text += "; linear modes: " + ", ".join(fmt(x) for x in lin) + f" {unit}"
            vals += list(lin)
        agrees = all(abs(o - p) <= TOL_FREQ * p for o, p in zip(ours, paper))
        return Claim(cid, claim, paper_text, text, vals, "yes" if agrees else "no", "-")

    rows.append(pair_claim("N-freq", "vehicle-alone natural frequencies", "1.592, 2.466 Hz",
                           PAPER["natural_frequencies"], fn, lin_f, "Hz",
                           " (undamped, vehicle alone)"))
    rows.append(pair_claim("N-speed", "speeds matching them, v = f lambda", "0.477, 0.740 m/s",
                           PAPER["critical_speeds"], vc, lin_v, "m/s"))

    e1 = numbers["example1"]["exact"]
    for i, k in enumerate(NAMES):
        pct = e1["change_percent"][k]
        ao, unit = display(k, e1["amplitude_without"][k])
        aw, _ = display(k, e1["amplitude_with"][k])
        paper_pct = PAPER["ex1_change_percent"][k]
        if not math.isfinite(pct):
            verdict = "n/a"
        elif abs(pct - paper_pct) <= TOL_PERCENT * abs(paper_pct):
            verdict = "yes"
        elif pct * paper_pct > 0:
            verdict = "sign only: the change is much " + (
                "smaller" if abs(pct) < abs(paper_pct) else "larger")
        else:
            verdict = "no: opposite sign"
        rows.append(Claim(
            f"E1-{k}", f"Example 1, steady-state amplitude of {k}: change due to "
            "interaction", f"{paper_pct:+.0f} %",
            f"{fmt_percent(pct)} (without {fmt(ao)} {unit}, with {fmt(aw)} {unit})", [pct, ao, aw],
            verdict, f"fig{4 + i:02d}_{k}_ex1.png"))
    sh = numbers["example1"]["mean_shift"]
    dy, _ = display("y", sh["y"])
    dpsi, _ = display("psi", sh["psi"])
    rows.append(Claim(
        "E1-shift", "Example 1: interaction shifts y and psi down (mean, with minus without)",
        "downward", f"y {fmt(dy)} mm, psi {fmt(dpsi)} deg", [dy, dpsi],
        "yes" if dy < 0 and dpsi < 0 else "no", "fig04_y_ex1.png, fig05_psi_ex1.png"))

    e2 = numbers["example2"]
    for i, k in enumerate(NAMES):
        ow, oo, raw = e2["oscillation"]["with"][k], e2["oscillation"]["without"][k], \
            e2["raw"]["with"][k]
        f, unit = DISPLAY[k]
        pct = change_percent(ow[1], ow[0])
        want = "decreases" if k == "y" else "grows"
        if not math.isfinite(pct):
            verdict = "n/a"
        else:
            verdict = "yes" if (pct < 0) == (k == "y") else "no"
        rows.append(Claim(
            f"E2-{k}", f"Example 2: with interaction the amplitude of {k} {want} "
            "with time (early vs late window)", want,
            f"oscillatory part, with: {fmt(ow[0] * f)} to {fmt(ow[1] * f)} {unit} "
            f"({fmt_percent(pct)}); "
            f"without: {fmt(oo[0] * f)} to {fmt(oo[1] * f)} {unit}; raw, with: "
            f"{fmt(raw[0] * f)} to {fmt(raw[1] * f)} {unit}",
            [ow[0] * f, ow[1] * f, pct, oo[0] * f, oo[1] * f, raw[0] * f, raw[1] * f],
            verdict, f"fig{9 + i:02d}_{k}_ex2.png"))

    sw = numbers["sweep"]
    for k, fig in (("y", "fig13_amp_y.png"), ("psi", "fig14_amp_psi.png")):
        f, unit = DISPLAY[k]
        c_time = sw["crossovers"][k].get("time", [])
        paper_v = PAPER["crossover"][k]

        brackets = sw["crossover_brackets"][k].get("time", [])
        dec = sw["crossover_decimals"].get("time", 3)
        ours = "time: " + _grid_crossings(c_time, brackets, dec)
        vals = [x for (v, _), b in zip(c_time, brackets) for x in (round(v, dec), *b)]
        refined = sw["crossovers_refined"][k].get("linear")
        if refined is not None:
            ours += "; linear, root-found: " + _crossings(refined)
            vals += [c[0] for c in refined]
        rows.append(Claim(
            f"S-{k}", f"sweep: with interaction the amplitude of {k} is higher below "
            "the crossover speed and lower above", f"crossover {paper_v:g} m/s", ours,
            vals, crossover_verdict(c_time, paper_v), fig))
    for k, fig in (("theta1", "fig15_amp_theta1.png"), ("theta2", "fig16_amp_theta2.png")):
        f, unit = DISPLAY[k]
        pw, po = sw["peaks"][k].get("time_with", []), sw["peaks"][k].get("time_without", [])

        largest = sw.get("largest", {}).get(k, {})

        def peaks(tag):
            return _peaks(sw["peaks"][k].get(tag, []), largest.get(tag), f, unit)
        ours = f"time, peaks with: {peaks('time_with')}; without: {peaks('time_without')}"
        if "linear_with" in sw["peaks"][k]:
            ours += (f"; linear, peaks with: {peaks('linear_with')}; without: "
                     f"{peaks('linear_without')}")
        vals = []
        for ps, tag in ((pw, "time_with"), (po, "time_without")):
            big = largest.get(tag)
            vals += [x for v, a in ps for x in (a * f, v)] if ps or big is None else \
                [big[1] * f, big[0]]
        if pw and po:
            rises, lower = pw[0][1] > po[0][1], pw[0][0] < po[0][0]
            verdict = {(True, True): "yes", (True, False): "rises, does not move lower",
                       (False, True): "moves lower, does not rise",
                       (False, False): "no"}[(rises, lower)]
            for ps in (pw, po):
                if len(ps) > 1 and ps[1][1] >= 0.99 * ps[0][1]:
                    verdict += " (two nearly equal peaks: 'the' peak is ambiguous)"
                    break
        else:
            verdict = ("n/a: no interior peak in the swept range " +
                       ("with or without interaction" if not pw and not po else
                        "without interaction" if pw else "with interaction")
                       + " (an end of the range is not a peak)")
        rows.append(Claim(
            f"S-{k}", f"sweep: the peak amplitude of {k} rises and moves to lower "
            "speeds with interaction (highest peak compared)", "rises, moves lower", ours, vals,
            verdict, fig))
    return rows
