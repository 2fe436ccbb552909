"""An exception raised inside the right-hand side reaches the user as itself under every
integrator (VODE, under Adams and AdamsNewton, calls the right-hand side again with the
exception still set: a SystemError unless the stepper keeps it)."""

from __future__ import annotations

import numpy as np
import pytest

import pinmm
from pinmm.errors import InputError
from pinmm.system.forces import ForceElement


class _FailsLate(ForceElement):
    """A generalized force of zero [N, N m] that raises from t = 0.5 s on."""

    def generalized_force(self, t, q, qd):
        if t > 0.5:
            raise RuntimeError(f"fails at t = {t}")
        return np.zeros(q.size)


@pytest.mark.parametrize("integrator", ["LSODA", "Adams", "AdamsNewton", "DOP853"])
@pytest.mark.parametrize("controller", [None, pinmm.control.PDGravity(400.0, 40.0)])
def test_a_force_element_that_raises_mid_run_is_named(integrator, controller):
    with pytest.raises(InputError, match=r"force element .* failed at t = 0\.50\d* s: fails at"):
        pinmm.simulate(pinmm.example_task(1), pinmm.Params(), t_end=1.0, progress=False,
                       integrator=integrator, forces=[_FailsLate()], controller=controller)
