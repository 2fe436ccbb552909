"""Shared fixtures: random states and random (asymmetric) parameters, the session-wide ones
(the Table I model, the viewer tests' run and browser), and the order of the test files."""

from __future__ import annotations

import os

import numpy as np
import pytest

import pinmm

#: A tag every process started by this test process inherits (meshcat servers, CLI
#: subprocesses and their children), so that leak checks count only this worker's processes
#: when the tests run in parallel (pytest-xdist).
os.environ["PINMM_TEST_TAG"] = str(os.getpid())


def random_params(rng: np.random.Generator) -> pinmm.Params:
    """Random physical parameters with c != e, l1 != l2, m1 != m2, b != a/2."""
    a = rng.uniform(0.6, 1.6)
    return pinmm.Params(
        m_B=rng.uniform(10, 40), I_G=rng.uniform(0.5, 4), a=a, b=rng.uniform(0.2, 0.8) * a,
        c=rng.uniform(-0.4, 0.4), e=rng.uniform(0.05, 0.5), k1=rng.uniform(500, 3000),
        k2=rng.uniform(500, 3000), c1=rng.uniform(10, 200), c2=rng.uniform(10, 200),
        l1=rng.uniform(0.3, 1.0), l2=rng.uniform(0.3, 1.0), m1=rng.uniform(1, 8),
        m2=rng.uniform(1, 8), U0=rng.uniform(0.0, 0.05), wavelength=rng.uniform(0.2, 2.0),
        v=rng.uniform(0.1, 1.0), v_f=rng.uniform(0.1, 1.0), g=9.81)


def random_state(rng: np.random.Generator):
    """(q, qd, qdd) with angles over full turns and rates of a few rad/s."""
    q = np.concatenate([rng.uniform(-2, 2, 1), rng.uniform(-0.2, 0.2, 1),
                        rng.uniform(-0.5, 0.5, 1), rng.uniform(-np.pi, np.pi, 2)])
    qd = rng.normal(0, 1.5, 5)
    qdd = rng.normal(0, 5, 5)
    return q, qd, qdd


@pytest.fixture
def rng():
    return np.random.default_rng(20011)


@pytest.fixture(scope="session")
def table_model():
    return pinmm.MobileManipulator()


@pytest.fixture(scope="session")
def result():
    """Example 1, 2 s (the viewer tests' run; tests/test_viz_*.py): one per test process."""
    return pinmm.simulate(pinmm.example_task(1), t_end=2.0)


@pytest.fixture(scope="session")
def browser():
    """One headless chromium (tests/test_viz_common.py says how) for every browser test of this
    test process: a launch costs about a CPU-second, and each test opens its own pages."""
    from test_viz_common import CHROMIUM, CHROMIUM_ARGS, need_chromium
    need_chromium()
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, timeout=30_000)
        try:
            yield b
        finally:
            b.close()


#: The test files that cost the most (CPU seconds in the default run, the costliest first;
#: measured with ``pytest -n 2`` and per-test CPU times). They are run first, so that the
#: workers of pytest-xdist (``--dist loadfile``: a file is one worker's unit) end together
#: rather than one running a costly file while the other has nothing left. Every other file
#: keeps its place after them, in collection order; a stale list only orders less well.
COSTLY_FIRST = ("test_report.py", "test_study.py", "test_control.py", "test_study_dask.py",
                "test_batch.py", "test_cli.py", "test_bad_inputs.py", "test_study_cli.py",
                "test_design_page.py", "test_events.py", "test_architecture.py",
                "test_simulate.py", "test_readme.py", "test_contact.py", "test_viz_browser.py",
                "test_viz_arm.py", "test_viz.py", "test_reference_contact.py",
                "test_impasse.py", "test_viz_server.py", "test_defects_issue18.py",
                "test_report_engineer.py", "test_road_iso8608.py", "test_linear.py")


def pytest_collection_modifyitems(config, items):
    """Order the tests file by file, :data:`COSTLY_FIRST` first (a stable sort: the tests of
    a file stay together and in their order)."""
    rank = {name: i for i, name in enumerate(COSTLY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
