"""``pinmm study SPEC.toml --out DIR``: table, resume, refusal, limits, plots, exit status."""

from __future__ import annotations

import socket

import pandas as pd
import pytest

from pinmm.cli import main
from pinmm.studies import Study
from pinmm.studies.storage import read_study

SPEC = """
t_end = 2.0
window = 1.0
outputs = ["amplitude:y", "rms:psi", "min:load_margin", "airborne_time"]
road = "iso8608:C"
[task]
example = 1
[grid]
v = {start = 0.2, stop = 0.5, num = 2}
seed = [0, 3]
[[plot]]
output = "amplitude:y"
x = "v"
y = "seed"
"""


@pytest.fixture
def spec(tmp_path):
    f = tmp_path / "spec.toml"
    f.write_text(SPEC)
    return f


def test_study_writes_the_table_and_plots_then_resumes(spec, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["study", str(spec), "--out", str(out), "--serial", "--quiet",
                 "--plot", "rms:psi,v"]) == 0
    text = capsys.readouterr().out
    assert "0 runs resumed" in text and "4 computed" in text and "finished 4" in text
    df, _ = read_study(out / "study.csv")
    expected = Study.from_toml(spec).run("serial", progress=False)
    pd.testing.assert_frame_equal(df, expected)
    assert (out / "plot_0_amplitude_y_v_seed.png").stat().st_size > 0
    assert (out / "plot_1_rms_psi_v.png").stat().st_size > 0
    assert main(["study", str(spec), "--out", str(out), "--quiet"]) == 0
    assert "4 runs resumed" in capsys.readouterr().out


def test_a_different_spec_in_the_same_folder_is_refused(spec, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["study", str(spec), "--out", str(out), "--serial", "--quiet"]) == 0
    spec.write_text(SPEC.replace("t_end = 2.0", "t_end = 2.5"))
    assert main(["study", str(spec), "--out", str(out), "--serial", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "refusing to resume" in err and "t_end" in err


def test_too_many_runs_need_yes(spec, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["study", str(spec), "--out", str(out), "--max-runs", "3"]) == 2
    err = capsys.readouterr().err
    assert "4 runs" in err and "--yes" in err
    assert not out.exists()


def test_bad_spec_names_the_key(spec, tmp_path, capsys):
    spec.write_text(SPEC.replace("seed = [0, 3]", "seed = [0, 3]\nzz = [1]"))
    assert main(["study", str(spec), "--out", str(tmp_path / "out")]) == 2
    assert "grid.zz" in capsys.readouterr().err
    spec.write_text(SPEC.replace('y = "seed"', 'y = "k1"'))
    assert main(["study", str(spec), "--out", str(tmp_path / "out")]) == 2
    assert "plot[0]" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_unreachable_scheduler_names_the_address(spec, tmp_path, capsys):
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    pytest.importorskip("distributed")
    assert main(["study", str(spec), "--out", str(tmp_path / "out"), "--scheduler",
                 address]) == 2
    err = capsys.readouterr().err
    assert address in err and len(err.strip().splitlines()) == 1
    # the scheduler is checked before the output folder is created: nothing is left behind
    assert not (tmp_path / "out").exists()


def test_a_spec_that_is_not_utf8_is_a_one_line_input_error(tmp_path, capsys):
    """It used to exit 1 as an internal error (UnicodeDecodeError)."""
    f = tmp_path / "latin1.toml"
    f.write_bytes("t_end = 2.0\n# caf\u00e9\n".encode("latin-1"))
    assert main(["study", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "internal error" not in err
    # "t_end = 2.0\n# caf" is 17 bytes: byte 17 is the latin-1 e-acute 0xe9
    assert "is not UTF-8 text (byte 17 is b'\\xe9')" in err
    assert not (tmp_path / "out").exists()


def test_runs_that_stop_early_exit_3(tmp_path, capsys):
    f = tmp_path / "spec.toml"
    f.write_text(SPEC.replace('road = "iso8608:C"', "").replace(
        "seed = [0, 3]", "").replace("v = {start = 0.2, stop = 0.5, num = 2}",
                                     "v_f = [0.3, 3.0]").replace('y = "seed"', ""))
    f.write_text(f.read_text().replace('x = "v"', 'x = "v_f"'))
    assert main(["study", str(f), "--out", str(tmp_path / "out"), "--serial", "--quiet"]) == 3
    text = capsys.readouterr().out
    assert "run 1 (v_f = 3.0)" in text and "before t_end" in text


def test_the_documented_spec_is_valid(tmp_path):
    """The spec shown by ``pinmm study --help`` parses into the study it describes."""
    from pinmm.cli import study as cli_study_module
    doc = cli_study_module.__doc__
    block = doc.split("::\n\n", 1)[1].split("\n\n", 1)[0]
    text = "\n".join(line[4:] for line in block.splitlines())
    f = tmp_path / "spec.toml"
    f.write_text(text)
    s = Study.from_toml(f)
    assert s.n_runs == 20 * 3 * 3
    assert s.grid["k1"] == (900.0, 1200.0, 1500.0) and len(s.grid["v"]) == 20
    assert s.runs[0].window == 5.0  # max(3 s, t_end / 3) on the random road
    assert s.plots == [{"output": "amplitude:y", "x": "v", "y": "k1"}]


# ----------------------------------------------------------------------- no process left behind
def _children(pid: int) -> list[int]:
    """The live (not zombie) processes whose parent is ``pid`` (from /proc)."""
    import os
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="reads /proc")
def test_pool_workers_end_when_the_study_is_killed(tmp_path):
    """`pinmm study` killed with SIGKILL used to leave its pool workers alive, re-parented to
    PID 1, minutes later."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path
    spec = tmp_path / "long.toml"
    spec.write_text('t_end = 30.0\noutputs = ["amplitude:y"]\n[task]\nexample = 1\n[grid]\n'
                    'k1 = {start = 900, stop = 1500, num = 400}\n')
    root = Path(__file__).resolve().parent.parent
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "pinmm", "study", str(spec), "--out",
                             str(tmp_path / "out"), "--processes", "2", "--quiet"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        for _ in range(200):  # the pool starts with the first run (at most 20 s)
            workers = _children(proc.pid)
            if len(workers) >= 2 or proc.poll() is not None:
                break
            time.sleep(0.1)
        assert proc.poll() is None and len(workers) == 2, (proc.poll(), workers)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        for _ in range(50):  # a few seconds at most
            survivors = [w for w in workers if _alive(w)]
            if not survivors:
                break
            time.sleep(0.1)
        assert survivors == []
    finally:
        if proc.poll() is None:
            proc.kill()
        for w in workers:  # the test's own processes, should any have survived
            if _alive(w):
                os.kill(w, signal.SIGKILL)
