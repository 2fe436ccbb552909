"""The design page's server without a browser: it listens on 127.0.0.1 only, refuses a foreign
Host or Origin header, a control's event redraws the curves from pinmm.apps.design.panels, an
invalid value is an error in the panel, the 3D run poses the URDF's visuals where Pinocchio
puts them, and ``pinmm design`` says how to install viser when it is missing and stops
cleanly on Ctrl-C."""

from __future__ import annotations

import functools
import math
import os
import signal
import subprocess
import sys
import time
import types

import numpy as np
import pytest

pytest.importorskip("viser")

import pinmm  # noqa: E402
from pinmm.cli import main  # noqa: E402
from pinmm.apps.design import panels  # noqa: E402
from pinmm.apps.design.panels import speed_grid  # noqa: E402
from pinmm.apps.design.run import RUN_DT, RUN_SECONDS, run_scene  # noqa: E402
from pinmm.apps.design.server import DesignServer  # noqa: E402
from pinmm.apps.design.session import DesignSession  # noqa: E402
from pinmm.viz import GROUND_OFFSET  # noqa: E402

from test_viz_common import http_get, listening  # noqa: E402


@pytest.fixture(scope="module")
def server(design_server):
    """The test run's design page server (conftest.py: one per test process)."""
    return design_server


@pytest.fixture(scope="module")
def session(server):
    """A session drawn through the server's shared GUI and scene, without its background
    threads (the run is computed on request)."""
    s = DesignSession(server.viser.gui, server.viser.scene, animate=False, background=False)
    yield s
    s.close()


def test_page_is_served_to_its_own_host_only(server):
    status, body = http_get(server.port, f"127.0.0.1:{server.port}")
    assert status == 200 and b"<html" in body.lower()
    status, _ = http_get(server.port, f"localhost:{server.port}")
    assert status == 200
    before = server.guard.refused
    for host in ("evil.example:%d" % server.port, "127.0.0.1", f"127.0.0.1:{server.port + 1}"):
        status, body = http_get(server.port, host)
        assert status == 403 and b"Host" in body
    status, body = http_get(server.port, f"127.0.0.1:{server.port}", origin="http://evil.example")
    assert status == 403 and b"Origin" in body
    status, _ = http_get(server.port, f"127.0.0.1:{server.port}",
                     origin=f"http://127.0.0.1:{server.port}")
    assert status == 200
    assert server.guard.refused == before + 4


def test_server_listens_on_loopback_only(server):
    for port in (server.port, server.viser.get_port()):
        addrs = listening(port)
        assert addrs and all(a == "0100007F" for a in addrs), (port, addrs)


def test_control_event_redraws_the_curves_from_panels(session):
    session.reset()
    before = session.plots["y"].data[1].copy()
    session.set_value("k1", 3000.0)
    assert session.params.k1 == 3000.0 and session.error is None
    p = pinmm.Params(k1=3000.0)
    d = panels(p, speeds=np.union1d(speed_grid(p), [p.v]))
    x, w, wo, mark = session.plots["y"].data
    np.testing.assert_array_equal(x, d.speeds)
    np.testing.assert_array_equal(w, d.amplitudes["with"]["y"] * 1e3)      # [mm]
    np.testing.assert_array_equal(wo, d.amplitudes["without"]["y"] * 1e3)
    assert mark[np.argmin(np.abs(x - p.v))] == 1.0 and mark.sum() == 1.0
    assert not np.array_equal(before, w)
    assert f"{d.modes.natural_frequencies[0]:.4g}" in session.modes_html.content


def test_invalid_value_is_an_error_in_the_panel_and_keeps_the_parameters(session):
    session.reset()
    session.set_value("k1", 50000.0)
    assert "outside the design range" in session.error
    assert "outside the design range" in session.status.content
    assert session.params == pinmm.Params()
    session.set_value("b", 2.0)  # in the page's range but beyond the wheelbase a = 1 m
    assert "must lie in [0, a]" in session.error and session.params.b == 0.4
    session.set_value("k2", 900.0)
    assert session.error is None and session.params.k2 == 900.0


@pytest.mark.slow
def test_options_change_what_is_computed(session):
    session.reset()
    session.set_value("example", "Example 2: Y = 0.35 X + 0.4 m")
    assert "not-level" in dict(session.last.banners)
    assert "not-level" in session.banner.content
    session.set_value("example", "Example 1: Y = 1.2 m")
    session.set_value("road", "ISO 8608 class D")
    assert session.last.random is not None and "class D" in session.random_html.content
    session.set_value("road", "harmonic (U0, wavelength)")
    session.set_value("interaction", False)
    assert session.last.interaction is False
    session.set_value("interaction", True)


def test_exports(session):
    session.reset()
    import tomllib
    assert pinmm.Params(**tomllib.loads(session.toml())["params"]) == pinmm.Params()
    assert session.csv().splitlines()[0].startswith("v [m/s],y with interaction [m]")


def test_run_poses_the_visuals_where_pinocchio_puts_them(session):
    session.reset()
    track = session.run_now()
    assert track is not None and track.status == "finished"
    t = track.t
    assert t[-1] == pytest.approx(RUN_SECONDS) and t.size == round(RUN_SECONDS / RUN_DT) + 1
    r = pinmm.simulate(pinmm.example_task(1), t_end=RUN_SECONDS, dt=RUN_DT, progress=False)
    mm = pinmm.MobileManipulator(r.params)
    k_ee = [v.name for v in track.visuals].index("end_effector_0")
    for i in (0, 123, t.size - 1):
        np.testing.assert_allclose(track.positions[i, k_ee, :2], mm.end_effector(r.q[i]),
                                   atol=1e-9)
    # the wheels sit on the drawn road: their bottoms at U(X_i) - GROUND_OFFSET
    road = pinmm.HarmonicRoad(r.params.U0, r.params.wavelength)
    wheels = [k for k, v in enumerate(track.visuals) if v.wheel is not None]
    assert len(wheels) == 2
    for k in wheels:
        v = track.visuals[k]
        pos = track.positions[:, k]
        X = r.q[:, 0] + (-r.params.b if v.wheel == 0 else r.params.a - r.params.b)
        np.testing.assert_allclose(pos[:, 0], X, atol=1e-12)
        np.testing.assert_allclose(pos[:, 1] - v.size[0], road.height(X) - GROUND_OFFSET,
                                   atol=1e-9)
    # springs run from each wheel centre to its axle point
    for w, key in enumerate(("rear", "front")):
        start, end = track.spring_start[:, w], track.spring_end[:, w]
        axle = np.array([mm.frame_positions(q)[f"{key}_axle"] for q in r.q[::100]])
        np.testing.assert_allclose(end[::100], axle, atol=1e-9)
        X = r.q[::100, 0] + (-r.params.b if w == 0 else r.params.a - r.params.b)
        np.testing.assert_allclose(start[::100, 0], X, atol=1e-12)


def test_the_view_poses_the_viser_nodes_from_the_track(session):
    """What the viser view sends for a sample is the track's pose of that sample: the nodes
    of the URDF visuals, the springs (unit zig-zag along +Y rotated onto the spring and
    stretched to its length) and the root, which keeps the CoM at X = 0."""
    session.reset()
    track = session.run_now()
    view = session.view
    view.draw(track)
    i = 217
    view.pose(i)
    assert tuple(view.root.position) == pytest.approx((-track.q[i, 0], 0.0, 0.0), abs=1e-6)
    for k, v in enumerate(track.visuals):
        np.testing.assert_allclose(view._nodes[v.name].position, track.positions[i, k],
                                   atol=1e-6)
        np.testing.assert_allclose(view._nodes[v.name].wxyz, track.wxyz[i, k], atol=1e-6)
    for w, key in enumerate(("rear", "front")):
        h = view._springs[key]
        d = track.spring_end[i, w] - track.spring_start[i, w]
        phi = 2 * math.atan2(h.wxyz[3], h.wxyz[0])  # rotation about Z
        top = np.asarray(h.position)[:2] + h.scale[1] * np.array([-math.sin(phi),
                                                                  math.cos(phi)])
        np.testing.assert_allclose(top, track.spring_end[i, w], atol=1e-6)
        assert h.scale[1] == pytest.approx(np.hypot(*d), abs=1e-6)


def test_run_scene_of_a_stopped_run_keeps_its_status():
    r = pinmm.simulate(pinmm.example_task(2), t_end=14.0, elbow=-1, progress=False)
    track = run_scene(r, pinmm.MobileManipulator(r.params), r.road)
    assert track.status == r.status != "finished" and track.t.size == r.t.size


def test_design_without_viser_says_how_to_install_it_in_one_line(monkeypatch, capsys):
    import pinmm.apps.design.server as server
    monkeypatch.setattr(server, "viser", None)  # as if the optional extra were not installed
    with pytest.raises(pinmm.ViewerError, match=r'pip install "pinmm\[design\]"'):
        DesignServer(port=0)
    assert main(["design", "--port", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'pip install "pinmm[design]"' in err


def test_design_rejects_a_bad_port(capsys):
    assert main(["design", "--port", "70000"]) == 2
    assert "--port = 70000" in capsys.readouterr().err


@pytest.mark.slow
def test_design_command_prints_its_url_and_stops_on_ctrl_c():
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # Ctrl-C reaches the child even when this run was started in the background (a shell then
    # starts it with SIGINT ignored, and a child inherits that)
    proc = subprocess.Popen([sys.executable, "-m", "pinmm", "design", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=functools.partial(signal.signal, signal.SIGINT,
                                                         signal.SIG_DFL))
    try:
        line = proc.stdout.readline()
        assert line.startswith("pinmm design: http://127.0.0.1:"), line
        port = int(line.split("http://127.0.0.1:", 1)[1].split("/", 1)[0])
        status, _ = http_get(port, f"127.0.0.1:{port}")
        assert status == 200
        children = f"/proc/{proc.pid}/task/{proc.pid}/children"
        deadline = time.monotonic() + 30
        workers = []
        while not workers and time.monotonic() < deadline:  # the run's worker process
            workers = open(children).read().split()
            time.sleep(0.1)
        assert workers
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "stopping the design page" in out
    time.sleep(0.2)
    assert listening(port) == []
    # no process left: the worker at once, multiprocessing's resource tracker once it sees
    # its pipe closed
    deadline = time.monotonic() + 10
    while any(os.path.exists(f"/proc/{w}") for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(os.path.exists(f"/proc/{w}") for w in workers)


@pytest.mark.slow
def test_run_worker_runs_reraises_restarts_and_stops():
    """The worker process runs a run, re-raises the run's error, is restarted when it died
    and ends with close()."""
    from pinmm.apps.design.worker import RunWorker
    w = RunWorker()
    try:
        pid = w.call("pid")
        assert pid == w.pid != os.getpid()
        p = pinmm.Params()
        track = w.call("compute_run", p, pinmm.example_task(1), 1, True, "unilateral",
                       pinmm.HarmonicRoad(p.U0, p.wavelength))
        assert track.status == "finished" and track.t.size == round(RUN_SECONDS / RUN_DT) + 1
        # a streaming function: its parts as they come, then its answer
        parts = []
        whole = w.call("run_stages", p, pinmm.example_task(1), 1, True, "unilateral",
                       pinmm.HarmonicRoad(p.U0, p.wavelength), on_part=parts.append)
        assert [part.t[-1] for part in parts] == [1.0]
        np.testing.assert_array_equal(whole.positions, track.positions)
        with pytest.raises(pinmm.ReachError):  # the worker's error, re-raised here
            w.call("compute_run", p.replace(l1=0.3, l2=0.3), pinmm.example_task(1), 1, True,
                   "unilateral", pinmm.HarmonicRoad(p.U0, p.wavelength))
        os.kill(pid, signal.SIGKILL)
        time.sleep(0.2)
        new = w.call("pid")  # a worker found dead is restarted
        assert new == w.pid != pid
    finally:
        w.close()
    assert not os.path.exists(f"/proc/{new}")  # ended and reaped
    with pytest.raises(pinmm.SimulationError, match="stopped"):
        w.call("pid")


def _send_and_wait_for_close(port: int, frame) -> int:
    """Open a websocket to the page as viser's client does, send ``frame``, read until the
    server closes the connection; returns the close code."""
    import viser
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect
    with connect(f"ws://127.0.0.1:{port}/", origin=f"http://127.0.0.1:{port}",
                 subprotocols=[f"viser-v{viser.__version__}"], open_timeout=10) as ws:
        ws.send(frame)
        try:
            while True:
                ws.recv(timeout=10)
        except ConnectionClosed as exc:
            return exc.rcvd.code if exc.rcvd is not None else -1
        except TimeoutError:
            return 0


def test_a_malformed_websocket_frame_is_one_line_and_the_server_keeps_serving(server,
                                                                                caplog):
    """Malformed frames used to print full tracebacks on the server's stderr."""
    import logging
    caplog.set_level(logging.ERROR, logger="websockets.server")
    assert _send_and_wait_for_close(server.port, b"\x01\x02garbage") == 1011
    assert _send_and_wait_for_close(server.port, "a text frame") == 1011
    for _ in range(50):  # the server logs after it has closed the connection
        records = [r for r in caplog.records if r.name == "websockets.server"]
        if len(records) >= 2:
            break
        time.sleep(0.1)
    assert len(records) == 2
    for r in records:
        assert r.exc_info is None and r.exc_text is None
        assert "\n" not in r.getMessage() and "the server keeps serving" in r.getMessage()
    assert "DecodeError: MessagePack data is malformed" in records[0].getMessage()
    assert "not a binary frame" in records[1].getMessage()
    status, body = http_get(server.port, f"127.0.0.1:{server.port}")
    assert status == 200 and b"<html" in body.lower()


# ------------------------------------------------------------------ the first page, streamed runs
def test_a_new_page_starts_from_what_the_server_computed_before(server):
    """The server computes the example's panels and run before a page asks; a new page is
    built with them: its plots hold the panels' curves from their creation, its 3D view the
    run, which is the run of the page's inputs (computed here again, in this process)."""
    from pinmm.apps.design.inputs import PageInputs, stored_run
    from pinmm.apps.design.run import compute_run
    assert server.wait_ready(120.0)
    inputs = PageInputs.example(1)
    stored = stored_run(inputs)
    assert stored is not None and stored.status == "finished"
    s = DesignSession(server.viser.gui, server.viser.scene, animate=False, background=False)
    try:
        assert s._track is stored and s.view.track is stored
        assert "time-domain run finished" in s.banner.content
        p = pinmm.Params()
        d = panels(p, speeds=np.union1d(speed_grid(p), [p.v]))
        x, w, wo, mark = s.plots["N1"].data
        np.testing.assert_array_equal(x, d.speeds)
        np.testing.assert_array_equal(w, d.amplitudes["with"]["N1"])
        np.testing.assert_array_equal(wo, d.amplitudes["without"]["N1"])
        np.testing.assert_array_equal(s.margin_plot.data[1], d.margins["with"])
        again = compute_run(*inputs.run_args())
        np.testing.assert_array_equal(stored.positions, again.positions)
        np.testing.assert_array_equal(stored.q, again.q)
    finally:
        s.close()


def test_a_page_during_the_warm_up_does_not_compute_the_first_run_again(server, session):
    """A page that asks for its run while the server's warm-up computes that same run (the
    example's) waits for it: the worker computes the first run once (a counting worker), and
    the page shows the warm-up's run as computed before."""
    import threading
    from pinmm.apps.design.inputs import PageInputs, forget, stored_run, warm_up
    assert server.wait_ready(120.0)
    track = stored_run(PageInputs.example(1))
    assert track is not None
    started = threading.Event()

    class CountingWorker:
        calls = 0

        def call(self, name, *args, on_part=None):
            assert name == "run_stages"
            CountingWorker.calls += 1
            started.set()
            time.sleep(0.5)  # the run takes a while: the page connects meanwhile
            return track

    worker = CountingWorker()
    session.reset()
    assert session.inputs() == PageInputs.example(1)
    forget()
    kept, session.worker = session.worker, worker
    warm = threading.Thread(target=warm_up, args=(worker, (1, 2)))
    try:
        warm.start()
        assert started.wait(120.0)
        got = session.run_now()  # the page, while the warm-up computes the run
        warm.join(60.0)
    finally:
        session.worker = kept
    assert CountingWorker.calls == 1
    assert got is track and stored_run(PageInputs.example(1)) is track
    assert "computed before" in session.run_text

def test_the_run_is_streamed_its_first_second_first():
    """run_stages yields the first FIRST_SECONDS and returns the whole run, each equal to
    pinmm.simulate over that time; a run that stops within its first part is returned as is."""
    from pinmm.apps.design.run import FIRST_SECONDS, run_stages
    from pinmm.apps.design.worker import drain
    p = pinmm.Params()
    road = pinmm.HarmonicRoad(p.U0, p.wavelength)
    parts = []
    whole = drain(run_stages(p, pinmm.example_task(1), 1, True, "unilateral", road),
                  parts.append)
    assert len(parts) == 1
    for track, t_end in ((parts[0], FIRST_SECONDS), (whole, RUN_SECONDS)):
        r = pinmm.simulate(pinmm.example_task(1), p, t_end=t_end, dt=RUN_DT, road=road,
                           contact="unilateral", progress=False)
        assert track.t[-1] == pytest.approx(t_end)
        np.testing.assert_array_equal(track.q, r.q)
    stops = pinmm.StraightLine(0.0, 1.55)  # near the reach: an impasse after 0.48 s
    parts = []
    track = drain(run_stages(p, stops, 1, True, "unilateral", road), parts.append)
    r = pinmm.simulate(stops, p, t_end=FIRST_SECONDS, dt=RUN_DT, progress=False)
    assert parts == [] and track.status == r.status == "impasse"
    np.testing.assert_array_equal(track.q, r.q)


def test_drain_hands_each_part_on_before_the_next_is_computed():
    from pinmm.apps.design.worker import drain
    log = []

    def stream():
        for k in range(3):
            log.append(f"computed {k}")
            yield k
        return "answer"

    assert drain(stream(), lambda k: log.append(f"part {k}")) == "answer"
    assert log == ["computed 0", "part 0", "computed 1", "part 1", "computed 2", "part 2"]


def test_a_session_shows_the_first_part_then_the_whole_run_it_continues(session):
    """run_now hands the animation two tracks, the first second and then the whole run
    (which continues it: the animation's clock goes on), and keeps the run: asked again for
    the same inputs it is not computed again."""
    from pinmm.apps.design.inputs import forget
    from pinmm.apps.design.run import FIRST_SECONDS
    session.reset()
    forget()
    epoch = session._scene_epoch
    track = session.run_now()
    assert session._scene_epoch == epoch + 2 and session._extends
    assert track.t[-1] == pytest.approx(RUN_SECONDS)
    assert 0 < session.run_first_wall <= session.run_wall
    assert session._track is track and "samples computed in" in session.run_text
    assert session.run_now() is track  # kept
    assert session._extends is False and "computed before" in session.run_text
    session.set_value("k1", 1500.0)
    other = session.run_now()
    assert other is not track and other.t[-1] == pytest.approx(RUN_SECONDS)
    assert not np.array_equal(other.q, track.q)
    assert FIRST_SECONDS < RUN_SECONDS


def test_page_inputs_keep_their_panels_equal_to_panels():
    from pinmm.apps.design.inputs import PageInputs, forget
    forget()
    inputs = PageInputs(pinmm.Params(k2=900.0), pinmm.example_task(1), interaction=False)
    d = inputs.panels()
    assert inputs.panels() is d
    assert PageInputs(pinmm.Params(k2=900.0), pinmm.example_task(1), interaction=False,
                      contact="bilateral").panels() is d  # the contact does not enter
    p = pinmm.Params(k2=900.0)
    ref = panels(p, interaction=False, speeds=np.union1d(speed_grid(p), [p.v]))
    for key in ("with", "without"):
        for name in ref.amplitudes[key]:
            np.testing.assert_array_equal(d.amplitudes[key][name], ref.amplitudes[key][name])
    assert d.banners == ref.banners and d.interaction is False
    forget()
    assert inputs.panels() is not d


class _Recorder:
    """A stand-in for viser's scene API: records each call (name, kwargs) and returns a
    handle whose attributes can be set."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        def call(*args, **kwargs):
            self.calls.append((name, args, kwargs))
            return types.SimpleNamespace(remove=lambda: None)
        return call


def test_the_view_has_one_material_kind_and_no_environment_map(session):
    """Every mesh of the 3D view is of one material kind (one shader program for the
    browser to compile), nothing is a line, no node casts or receives shadows, and the
    environment map is replaced by an ambient light."""
    from pinmm.apps.design.scene import AMBIENT, ViserScene
    from pinmm.apps.design.visuals import MATERIAL
    session.reset()
    track = session.run_now()
    rec = _Recorder()
    ViserScene(rec).draw(track)
    meshes = [c for c in rec.calls if c[0] in ("add_box", "add_cylinder", "add_icosphere",
                                               "add_mesh_simple")]
    assert len(meshes) >= len(track.visuals) + 5
    for name, _, kwargs in meshes:
        assert {k: kwargs[k] for k in MATERIAL} == MATERIAL, (name, kwargs)
    assert not [c for c in rec.calls if c[0] == "add_line_segments"]
    assert ("configure_environment_map", (None,), {}) in rec.calls
    assert [c[2]["intensity"] for c in rec.calls if c[0] == "add_light_ambient"] == [AMBIENT]
    assert ("configure_default_lights", (True,), {"cast_shadow": False}) in rec.calls


def test_the_ground_fills_the_road_s_underside_with_few_triangles():
    """The ground under the drawn road: the same area as the band from the road down to
    the bottom (the trapezoid rule on the road's points), in one sliver per road point
    down to the road's lowest point and one rectangle below it."""
    from pinmm.apps.design.scene import _ground
    X = np.linspace(-3.0, 6.0, 1351)
    road = np.column_stack([X, 0.03 * np.sin(2 * np.pi * X / 0.3) - 0.15])
    V, F = _ground(road, 1.5, -0.004)
    bottom = road[:, 1].min() - 1.5
    a, b = V[F[:, 1], :2] - V[F[:, 0], :2], V[F[:, 2], :2] - V[F[:, 0], :2]
    area = 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum()
    h = road[:, 1] - bottom
    want = float(np.sum(0.5 * (h[1:] + h[:-1]) * np.diff(X)))
    assert area == pytest.approx(want, rel=1e-12)
    assert len(F) == 2 * (len(X) - 1) + 2 and np.all(V[:, 2] == -0.004)
    assert V[:, 1].min() == pytest.approx(bottom, abs=1e-15)
    tall = V[F, 1].max(axis=1) - V[F, 1].min(axis=1)
    assert np.sum(tall > 0.1) == 2  # only the rectangle's two triangles span the depth
