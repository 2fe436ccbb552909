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
def design_server():
    """One design page server (Example 1, the defaults of ``pinmm design``) for the tests of
    this test process that need a running one and no other settings (tests/test_design_page.py,
    test_viz_guard.py, test_report_engineer.py, one work unit of the test run: SHARED_UNITS):
    each server starts a worker process and warms up (about 2 CPU-s); stopped at the end."""
    pytest.importorskip("viser")
    from pinmm.apps.design.server import DesignServer
    s = DesignServer(port=0)
    try:
        yield s
    finally:
        s.stop()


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


#: Test files that share a costly session fixture of this file, each group one work unit of
#: pytest-xdist (one worker runs it all, so the fixture is built once per test run rather than
#: once on each worker): the design page server (design_server), and the headless chromium
#: (browser) with the viewer tests' run (result).
SHARED_UNITS = {
    "design server": ("test_design_page.py", "test_viz_guard.py", "test_report_engineer.py"),
    "browser": ("test_viz_browser.py", "test_viz_arm.py", "test_viz_server.py",
                "test_viz_cli.py", "test_design_arm.py", "test_design_browser.py",
                "test_viz.py", "test_results_io.py"),
}
UNIT_OF = {f: unit for unit, files in SHARED_UNITS.items() for f in files}

#: What the costliest test files cost [CPU-s] (their tests' setup, call and teardown, with the
#: processes they start; measured with ``-n 0`` and a per-test CPU clock), in the default run
#: (``-m 'not slow'``) and in CI's ``-m slow`` run. A run takes its files the costliest
#: first, so that the workers of pytest-xdist (``--dist loadfile``: a file is one worker's
#: unit, its module fixtures built once) end together rather than one running a costly file
#: while the other has nothing left. Every other file keeps its place after them, in
#: collection order; stale numbers only order less well. A group of SHARED_UNITS costs the sum of
#: its files.
DEFAULT_COSTS = {
    "test_report.py": 40.0, "test_study.py": 9.0, "test_control.py": 5.5,
    "test_study_dask.py": 7.5, "test_bad_inputs.py": 1.9, "test_cli.py": 5.4,
    "test_viz_browser.py": 4.1, "test_design_page.py": 2.6, "test_viz.py": 3.8,
    "test_viz_arm.py": 3.2, "test_study_cli.py": 3.0, "test_architecture.py": 2.5,
    "test_design_arm.py": 2.7, "test_road_iso8608.py": 2.6, "test_viz_server.py": 2.5,
    "test_events.py": 2.0, "test_driver_batches.py": 2.1, "test_contact.py": 2.0,
    "test_impasse.py": 1.8, "test_report_engineer.py": 0.3, "test_linear.py": 1.6,
    "test_viz_guard.py": 0.5, "test_arm_simulate.py": 1.5, "test_simulate.py": 1.3,
    "test_results_io.py": 1.3, "test_batch.py": 1.2, "test_model.py": 1.2,
    "test_analysis.py": 1.1, "test_viz_cli.py": 1.0}
SLOW_COSTS = {
    "test_reference_contact.py": 105.3, "test_report_example3.py": 68.8,
    "test_report.py": 55.0, "test_random_response.py": 12.9, "test_batch.py": 11.4,
    "test_design_browser.py": 9.1, "test_simulate.py": 7.2, "test_design_page.py": 6.4,
    "test_impasse.py": 5.3, "test_events.py": 4.5, "test_viz_cli.py": 3.9,
    "test_design_arm.py": 3.4, "test_liftoff.py": 3.4, "test_viz_server.py": 3.4,
    "test_readme.py": 3.2, "test_viz_arm.py": 3.1, "test_contact.py": 3.0,
    "test_cli_arm.py": 2.8, "test_arm_simulate.py": 2.2, "test_control.py": 5.0,
    "test_linear.py": 1.5}


def file_costs(markexpr: str) -> dict:
    """The cost table [CPU-s] of a run selected by ``-m markexpr``: the default run's, the slow
    run's, or (any other selection) their sum."""
    expr = " ".join(markexpr.split())
    if expr == "not slow":
        return DEFAULT_COSTS
    if expr == "slow":
        return SLOW_COSTS
    return {f: DEFAULT_COSTS.get(f, 0.0) + SLOW_COSTS.get(f, 0.0)
            for f in DEFAULT_COSTS.keys() | SLOW_COSTS.keys()}


def work_unit(nodeid: str) -> str:
    """The work unit of pytest-xdist that runs a test: its file's SHARED_UNITS group, or its
    file (``--dist loadfile``)."""
    path = nodeid.split("::", 1)[0]
    return UNIT_OF.get(path.rsplit("/", 1)[-1], path)


def pytest_collection_modifyitems(config, items):
    """Order the tests work unit by work unit (a file, or a group of SHARED_UNITS), the
    costliest units of :func:`file_costs` first (a stable sort: the tests of a file stay
    together and in their order; units of no cost keep their place, after the others)."""
    costs = file_costs(config.getoption("markexpr") or "")
    files = {item.nodeid.split("::", 1)[0] for item in items}
    unit_cost: dict = {}
    for path in files:
        unit = work_unit(path)
        unit_cost[unit] = unit_cost.get(unit, 0.0) + costs.get(path.rsplit("/", 1)[-1], 0.0)

    def key(item):
        unit = work_unit(item.nodeid)
        return -unit_cost[unit], unit if unit_cost[unit] else ""

    items.sort(key=key)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """``--dist loadfile`` with the groups of SHARED_UNITS: each group is one work unit."""
    if config.getvalue("dist") != "loadfile":
        return None
    from xdist.scheduler import LoadFileScheduling

    class SharedFixtureScheduling(LoadFileScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return work_unit(nodeid)

    return SharedFixtureScheduling(config, log)
