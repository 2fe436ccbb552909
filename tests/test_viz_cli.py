"""``pinmm view`` and ``pinmm animate`` (pinmm.cli.view): options checked before simulating,
the offline animation, and a live view that serves until Ctrl-C."""

from __future__ import annotations

import argparse
import functools
import io
import os
import re
import signal
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import pytest

import pinmm.cli.view as view
from pinmm.errors import InputError, OutputError, ViewerError

from test_viz_common import REPO, VIEWPORT, listening, pinmm_servers, port_of


def _parse(adder, argv):
    return adder(argparse.ArgumentParser()).parse_args(argv)


def _no_simulation(monkeypatch):
    """Make any simulation fail loudly: the options must be rejected before it."""
    import pinmm.simulate  # noqa: F401  (pinmm.simulate the attribute is the function)

    def boom(*a, **k):
        raise AssertionError("simulate() was called before the options were validated")
    monkeypatch.setattr(sys.modules["pinmm.simulate"], "simulate", boom)


def test_cli_animate_writes_html_and_leaves_no_server(tmp_path, result, capsys):  # noqa: F811
    before = pinmm_servers()
    out = tmp_path / "a.html"
    args = _parse(view.add_animate_arguments, ["--example", "2", "--t-end", "0.5", "--elbow",
                                               "1", "--set", "k1=1500", "--html", str(out)])
    assert view.cli_animate(args) == 0
    text = out.read_text(encoding="utf-8")
    assert "Example 2" in text and "MeshCat.Viewer" in text
    assert f"wrote {out}" in capsys.readouterr().out
    saved = result.to_json(tmp_path / "r.json")
    args = _parse(view.add_animate_arguments, ["--result", str(saved), "--html",
                                               str(tmp_path / "b.html"), "--no-interaction"])
    assert view.cli_animate(args) == 0 and (tmp_path / "b.html").is_file()
    args = _parse(view.add_animate_arguments, ["--result", str(saved), "--set", "k1=1"])
    with pytest.raises(InputError, match="--set"):
        view.cli_animate(args)
    assert pinmm_servers() == before


@pytest.mark.parametrize("argv,match", [
    (["view", "--port", "99999"], r"--port 99999 is invalid: must be a TCP port in 1\.\.65535"),
    (["view", "--port", "-3"], r"--port -3 is invalid"),
    (["view", "--timeout", "0"], r"--timeout = 0\.0 is invalid: must be a positive number"),
    (["view", "--timeout", "nan"], r"--timeout = nan is invalid"),
    (["view", "--html", "{tmp}"], r"--html: cannot write the HTML file '{tmp}': it is a folder"),
    (["animate", "--html", "{tmp}"], r"--html: cannot write the HTML file '{tmp}': it is a "
                                     r"folder"),
    (["animate", "--html", "{tmp}/no/such/dir/a.html"],
     r"the folder '{tmp}/no' does not exist \(pinmm does not create folders"),
    (["view", "--html", "{tmp}/no/a.html"], r"the folder '{tmp}/no' does not exist"),
    (["animate", "--html", "{tmp}/file.txt/a.html"], r"'{tmp}/file.txt' is a file, not a folder"),
])
def test_cli_rejects_bad_options_before_simulating(argv, match, tmp_path, monkeypatch, capsys):
    from pinmm.cli import main
    _no_simulation(monkeypatch)
    (tmp_path / "file.txt").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"pinmm {argv[0]}: error: "), err
    assert re.search(match.replace("{tmp}", re.escape(str(tmp_path))), err), err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]  # nothing created


def test_cli_rejects_an_unwritable_html_path(tmp_path, monkeypatch):
    """(Permissions cannot be denied to root, so os.access is stubbed for the folder.)"""
    _no_simulation(monkeypatch)
    real = os.access
    monkeypatch.setattr(os, "access",
                        lambda p, mode: False if Path(p) == tmp_path else real(p, mode))
    args = _parse(view.add_animate_arguments, ["--html", str(tmp_path / "a.html")])
    with pytest.raises(OutputError, match=r"the folder .* is not writable"):
        view.cli_animate(args)
    args = _parse(view.add_view_arguments, ["--html", str(tmp_path / "a.html")])
    with pytest.raises(OutputError, match=r"is not writable"):
        view.cli_view(args, out=io.StringIO())


def test_view_help_says_it_serves_until_ctrl_c(capsys):
    from pinmm.cli import main
    assert main(["view", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "until Ctrl-C" in text
    assert "default: no limit, serve until Ctrl-C" in text  # --timeout is opt-in


def test_cli_view_without_browser_and_timeout_stops_server():
    before = pinmm_servers()
    out = io.StringIO()
    args = _parse(view.add_view_arguments, ["--t-end", "0.2", "--port", "0", "--timeout", "0.5"])
    with pytest.raises(ViewerError, match=r"no browser connected .* within 0\.5 s \(--timeout\)"):
        view.cli_view(args, out=out, poll=0.05)
    assert "stops if no browser connects within 0.5 s" in out.getvalue()
    assert pinmm_servers() == before


def test_cli_view_serves_until_ctrl_c_without_a_time_limit(monkeypatch):
    """Without --timeout, no browser for (simulated) days is no reason to stop: only Ctrl-C
    stops it, with exit status 0 and the server gone."""
    before = pinmm_servers()
    clock = {"now": 0.0, "sleeps": 0, "alive": []}

    def sleep(s):
        clock["sleeps"] += 1
        clock["now"] += 86_400.0  # a day per poll
        clock["alive"].append(len(pinmm_servers() - before))
        if clock["sleeps"] >= 5:
            raise KeyboardInterrupt
    fake = types.SimpleNamespace(monotonic=lambda: clock["now"], sleep=sleep,
                                 perf_counter=time.perf_counter)
    monkeypatch.setattr(view, "time", fake)
    out = io.StringIO()
    args = _parse(view.add_view_arguments, ["--t-end", "0.2", "--port", "0"])
    assert view.cli_view(args, out=out) == 0
    text = out.getvalue()
    assert "serving until Ctrl-C)" in text and "stopping the viewer" in text
    assert clock["alive"] == [1] * 5  # the server ran through five "days"
    assert pinmm_servers() == before


@pytest.mark.browser
@pytest.mark.slow
def test_cli_view_end_to_end(browser):  # noqa: F811
    """``python -m pinmm view``: prints the URL, serves a browser, stops on Ctrl-C."""
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-u", "-m", "pinmm", "view", "--t-end", "0.5",
                             "--port", "0"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env, cwd=REPO,
                            # Ctrl-C reaches it even when this run was started in the
                            # background (SIGINT ignored there, and inherited)
                            preexec_fn=functools.partial(signal.signal, signal.SIGINT,
                                                         signal.SIG_DFL))
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()
    page = None
    try:
        deadline = time.monotonic() + 60  # hang guard only
        url = None
        while url is None and time.monotonic() < deadline and proc.poll() is None:
            for line in list(lines):
                m = re.search(r"(http://127\.0\.0\.1:\d+/static/)", line)
                if m:
                    url = m.group(1)
            time.sleep(0.05)
        assert url, lines
        assert any("serving until Ctrl-C" in x for x in lines), lines
        servers = pinmm_servers()
        assert servers
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(url)
        while time.monotonic() < deadline and not any("browser connected" in x for x in lines):
            time.sleep(0.05)
        assert any("browser connected" in x for x in lines), lines
        page.wait_for_function("() => viewer.animator.actions.length > 0", timeout=15_000)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=15) == 0, lines
        reader.join(timeout=5)
        assert any("stopping the viewer" in x for x in lines), lines
        assert not listening(port_of(url))
        time.sleep(0.2)
        assert not (servers & pinmm_servers())
    finally:
        if page is not None:
            page.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)


def test_animate_accepts_the_simulate_task_options(tmp_path, capsys):
    from pinmm.cli import main
    out = tmp_path / "line.html"
    assert main(["animate", "--alpha", "0.1", "--beta", "1.1", "--t-end", "0.3",
                 "--method", "paper", "--html", str(out)]) == 0
    assert out.stat().st_size > 100_000
    assert "Y = 0.1 X + 1.1 m" in out.read_text()


def test_animate_rejects_an_empty_or_unwritable_html_path(tmp_path, capsys, monkeypatch):
    from pinmm.cli import main
    _no_simulation(monkeypatch)
    monkeypatch.chdir(tmp_path)
    assert main(["animate", "--t-end", "0.2", "--html", ""]) == 2
    assert "must name an HTML file" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
    assert main(["animate", "--t-end", "0.2", "--html", "/proc/pinmm.html"]) == 2
    assert "cannot write the HTML file '/proc/pinmm.html'" in capsys.readouterr().err
