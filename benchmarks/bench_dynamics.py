"""Accuracy and cost of the dynamics: pinmm vs raw Pinocchio vs the paper's closed forms.

Measures, in one run and interleaved (so machine noise hits all alike):
- inverse dynamics: pinmm.MobileManipulator.inverse_dynamics, raw ``pin.rnea`` (same model and
  data, weight compensation applied by hand), and the hand-derived closed forms
  (``pinmm.paper.generalized_forces``);
- forward dynamics: pinmm ``forward_dynamics``, raw ``pin.aba``, and the closed forms (M by unit
  accelerations + dense solve, ``pinmm.paper.forward_dynamics``).
Accuracy: the max relative difference to the raw Pinocchio result over random states.
Target: pinmm within 3x of the raw Pinocchio call (a thin wrapper).

    python benchmarks/bench_dynamics.py [--json benchmarks/results/bench_dynamics.json]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import pinmm  # noqa: E402
from _common import write_json  # noqa: E402
from pinmm import paper  # noqa: E402


def per_call(fn, args_list, repeats: int = 7) -> float:
    """Best-of-``repeats`` mean time per call [s] over ``args_list``."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for a in args_list:
            fn(*a)
        best = min(best, (time.perf_counter() - t0) / len(args_list))
    return best


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", default=str(Path(__file__).parent / "results" / "bench_dynamics.json"))
    ap.add_argument("--states", type=int, default=2000)
    args = ap.parse_args(argv)

    rng = np.random.default_rng(1)
    mm = pinmm.MobileManipulator()
    p = mm.params
    model, data = mm.model, mm.data
    w = np.array([0.0, p.m_B * p.g, 0, 0, 0])
    states = [(rng.uniform(-np.pi, np.pi, 5), rng.normal(0, 2, 5), rng.normal(0, 5, 5))
              for _ in range(args.states)]

    def raw_rnea(q, qd, qdd):
        return pin.rnea(model, data, q, qd, qdd)

    def raw_aba(q, qd, tau):
        return pin.aba(model, data, q, qd, tau)

    # accuracy against the raw Pinocchio call (with the weight compensation applied by hand)
    err = {"inverse_dynamics": {"pinmm": 0.0, "paper": 0.0},
           "forward_dynamics": {"pinmm": 0.0, "paper": 0.0}}
    for q, qd, x in states[:500]:
        ref = raw_rnea(q, qd, x) - w
        scale = max(1.0, np.max(np.abs(ref)))
        err["inverse_dynamics"]["pinmm"] = max(err["inverse_dynamics"]["pinmm"],
                                               np.max(np.abs(mm.inverse_dynamics(q, qd, x) - ref)) / scale)
        err["inverse_dynamics"]["paper"] = max(err["inverse_dynamics"]["paper"],
                                               np.max(np.abs(paper.generalized_forces(p, q, qd, x) - ref)) / scale)
        tau = 20 * x
        ref = raw_aba(q, qd, tau + w)
        scale = max(1.0, np.max(np.abs(ref)))
        err["forward_dynamics"]["pinmm"] = max(err["forward_dynamics"]["pinmm"],
                                               np.max(np.abs(mm.forward_dynamics(q, qd, tau) - ref)) / scale)
        err["forward_dynamics"]["paper"] = max(err["forward_dynamics"]["paper"],
                                               np.max(np.abs(paper.forward_dynamics(p, q, qd, tau) - ref)) / scale)

    fd_states = [(q, qd, 20 * x) for q, qd, x in states]
    few = states[:200]
    few_fd = fd_states[:200]
    cost = {"inverse_dynamics": {}, "forward_dynamics": {}}
    # interleave: each round measures every variant once
    rounds = {k: [] for k in ("id_raw", "id_pinmm", "id_paper", "fd_raw", "fd_pinmm", "fd_paper")}
    for _ in range(5):
        rounds["id_raw"].append(per_call(raw_rnea, states, 1))
        rounds["id_pinmm"].append(per_call(mm.inverse_dynamics, states, 1))
        rounds["id_paper"].append(per_call(lambda q, qd, x: paper.generalized_forces(p, q, qd, x), few, 1))
        rounds["fd_raw"].append(per_call(raw_aba, fd_states, 1))
        rounds["fd_pinmm"].append(per_call(mm.forward_dynamics, fd_states, 1))
        rounds["fd_paper"].append(per_call(lambda q, qd, t: paper.forward_dynamics(p, q, qd, t), few_fd, 1))
    best = {k: min(v) for k, v in rounds.items()}
    for kind, pre in (("inverse_dynamics", "id"), ("forward_dynamics", "fd")):
        raw = best[f"{pre}_raw"]
        cost[kind] = {
            "raw_pinocchio_us": raw * 1e6,
            "pinmm_us": best[f"{pre}_pinmm"] * 1e6,
            "paper_closed_form_us": best[f"{pre}_paper"] * 1e6,
            "pinmm_over_raw": best[f"{pre}_pinmm"] / raw,
            "paper_over_raw": best[f"{pre}_paper"] / raw,
        }
    out = {"states": args.states, "max_relative_error_vs_raw_pinocchio": err, "cost": cost,
           "target": "pinmm within 3x of the raw Pinocchio call",
           "target_met": all(cost[k]["pinmm_over_raw"] < 3.0 for k in cost),
           "pinocchio": pin.__version__, "numpy": np.__version__}
    print(f"{'':18s} {'raw pin [us]':>13s} {'pinmm [us]':>11s} {'paper [us]':>11s} "
          f"{'pinmm/raw':>10s} {'paper/raw':>10s} {'err pinmm':>10s} {'err paper':>10s}")
    for kind in cost:
        c, e = cost[kind], err[kind]
        print(f"{kind:18s} {c['raw_pinocchio_us']:13.2f} {c['pinmm_us']:11.2f} "
              f"{c['paper_closed_form_us']:11.2f} {c['pinmm_over_raw']:10.2f} "
              f"{c['paper_over_raw']:10.1f} {e['pinmm']:10.1e} {e['paper']:10.1e}")
    print(f"target (pinmm within 3x of raw): {'met' if out['target_met'] else 'NOT met'}")
    write_json(out, args.json)
    return out


if __name__ == "__main__":
    main()
