"""The design page's plots, read by an engineer: each says which line is with dynamic
interaction and which without (a legend), drawn through the page's own GUI without a browser.

(The report's items of the same issue are tested in tests/test_report.py, on its one
reproduction fixture.)"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("viser")

import pinmm  # noqa: E402
from pinmm.apps.design import panels  # noqa: E402
from pinmm.apps.design.session import DesignSession  # noqa: E402
from pinmm.apps.design.panels import speed_grid  # noqa: E402


@pytest.fixture(scope="module")
def session(design_server):
    """A session on the test run's design page server (conftest.py)."""
    s = DesignSession(design_server.viser.gui, design_server.viser.scene, animate=False,
                      background=False)
    try:
        yield s
    finally:
        s.close()


def test_design_page_plots_have_a_legend_naming_with_and_without_interaction(session):
    """Every curve plot and the margin plot show a legend; its entries name the with- and
    the without-interaction line, drawn differently, and the entry named "with interaction"
    is the series that holds the with-interaction amplitudes of pinmm.apps.design.panels (y in
    mm)."""
    session.reset()
    handles = dict(session.plots, margin=session.margin_plot)
    assert set(handles) >= {"y", "psi", "tau1", "N1", "margin"}
    for name, h in handles.items():
        assert h.legend["show"] is True, name
        labels = [s.get("label") for s in h.series]
        assert labels[1:3] == ["with interaction", "without interaction"], (name, labels)
        w, wo = h.series[1], h.series[2]
        assert (w.get("stroke"), w.get("dash")) != (wo.get("stroke"), wo.get("dash")), name
    p = pinmm.Params()
    d = panels(p, speeds=np.union1d(speed_grid(p), [p.v]))
    _, w, wo, _ = session.plots["y"].data
    np.testing.assert_array_equal(w, d.amplitudes["with"]["y"] * 1e3)
    np.testing.assert_array_equal(wo, d.amplitudes["without"]["y"] * 1e3)
    np.testing.assert_array_equal(session.margin_plot.data[1], d.margins["with"])
    assert session.random_plot.legend["show"] is True
