"""Canary for the upstream Pinocchio defect that pinmm.linear works around.

docs/upstream/composite_joint_derivatives.py is a standalone reproducer (pin + numpy only):
Pinocchio's analytical derivatives (computeRNEADerivatives, point classic acceleration
derivatives) disagree with finite differences of its own rnea / forwardKinematics for a
JointModelComposite(PX, PY, RZ) root, and agree for the same system built as a serial chain.
The test runs it as a user would (a subprocess) and checks its verdict. When Pinocchio fixes
the defect this test FAILS on purpose: the reproducer then exits 0, and pinmm's serial twin
(pinmm/linear/model.py, docs/pinocchio-notes.md) can be retired.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = (Path(__file__).resolve().parents[1] / "docs" / "upstream"
          / "composite_joint_derivatives.py")
SUMMARY = re.compile(r"^summary: composite max error (\S+), serial max error (\S+), "
                     r"tolerance (\S+) -> (.+)$", re.MULTILINE)
ROW = re.compile(r"^(RNEA dtau/dq|RNEA dtau/dv|tip acc d/dq|tip acc d/dv)\s+"
                 r"(composite|serial)((?:\s+\S+){4})$", re.MULTILINE)


@pytest.fixture(scope="module")
def run():
    """The reproducer's completed process (run once, as a user would)."""
    return subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True,
                          timeout=120, check=False)


def test_reproducer_is_standalone():
    """The reproducer imports pinocchio and numpy only (it must be pasteable upstream)."""
    imports = re.findall(r"^\s*(?:import|from)\s+(\w+)", SCRIPT.read_text(), re.MULTILINE)
    assert set(imports) == {"sys", "numpy", "pinocchio"}, imports


def test_composite_root_derivatives_are_still_wrong_upstream(run):
    """Exit code 1, composite error far above FD noise, serial error at FD noise (~1e-8)."""
    out = run.stdout
    m = SUMMARY.search(out)
    assert m is not None, f"no summary line in the reproducer's output:\n{out}\n{run.stderr}"
    err_composite, err_serial, tol = (float(m.group(i)) for i in (1, 2, 3))
    assert run.returncode != 2, f"reproducer inconclusive:\n{out}"
    # the reference (serial chain) agrees with finite differences to FD noise
    assert err_serial < 1e-7, out
    assert run.returncode == 1 and m.group(4) == "DEFECT PRESENT", (
        "Pinocchio's composite-joint derivatives now match finite differences: the upstream "
        "defect is fixed, pinmm.linear's serial twin can go (docs/pinocchio-notes.md).\n" + out)
    # the composite's error is a physics-sized error (N/rad), not finite-difference noise
    assert err_composite > max(1.0, tol), out


def test_reproducer_table_locates_the_defect_in_the_composite_columns(run):
    """The serial rows are at FD noise in every column; the composite's RNEA dtau/dq error
    sits in the psi column (the composite's own rotation), the child joint's column is clean."""
    rows = {(k, model): [float(x) for x in vals.split()]
            for k, model, vals in ROW.findall(run.stdout)}
    assert len(rows) == 8, run.stdout
    for (k, model), cols in rows.items():
        if model == "serial":
            assert max(cols) < 1e-7, (k, cols)
    _, _, psi, theta = rows[("RNEA dtau/dq", "composite")]
    assert psi > 1.0 and theta < 1e-7, rows
    assert max(rows[("RNEA dtau/dv", "composite")]) > 1.0, rows
    assert max(rows[("tip acc d/dq", "composite")]) > 1e-2, rows
