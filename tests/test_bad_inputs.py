"""Inputs that used to take the machine down or hang (issue 20): each is refused before
anything of its size is allocated, in a subprocess under a 2 GB address-space limit, within
10 s each (a hang guard, not a timing assert), with exit status 2 and one line on stderr that
gives the estimate and the option that raises the limit. The four commands run one after the
other in one child Python (``python -m pinmm`` each, its stdout and stderr file descriptors
captured apart): one interpreter start instead of four, about 1.5 CPU-s each."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import types
from pathlib import Path

import pytest

import pinmm
from pinmm._checks import check_resolved, check_size
from pinmm.road import ISO8608Road, MeasuredRoad, road_from_spec
from pinmm.road.iso8608 import BYTES_PER_HARMONIC, MAX_HARMONICS
from pinmm.road.measured import MAX_PROFILE_BYTES, MAX_PROFILE_SAMPLES

ROOT = Path(__file__).resolve().parent.parent
LIMIT = 2 << 30  # 2 GiB of address space
#: The hang guard of each command [s].
TIMEOUT = 10

#: What the child runs: each command as ``python -m pinmm ARGV`` does (runpy of pinmm's
#: __main__, sys.argv set), with fds 1 and 2 on files of its own, catching its exit, under an
#: alarm of TIMEOUT s; an exception that escapes (the alarm's TimeoutError too) is printed as
#: a traceback on that stderr with status 1, as the interpreter would. It prints each
#: command's status and stderr as JSON.
CHILD = """
import json, os, runpy, signal, sys, tempfile, traceback
def alarm(signum, frame):
    raise TimeoutError(f"still running after {timeout} s")
signal.signal(signal.SIGALRM, alarm)
out = {}
timeout = int(sys.argv[2])
for name, argv in json.loads(sys.argv[1]).items():
    files = [tempfile.TemporaryFile(), tempfile.TemporaryFile()]
    sys.stdout.flush(); sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    os.dup2(files[0].fileno(), 1); os.dup2(files[1].fileno(), 2)
    sys.argv = ["pinmm", *argv]
    signal.alarm(timeout)
    try:
        runpy.run_module("pinmm", run_name="__main__", alter_sys=True)
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:
        traceback.print_exc()
        code = 1
    signal.alarm(0)
    sys.stdout.flush(); sys.stderr.flush()
    os.dup2(saved[0], 1); os.dup2(saved[1], 2)
    files[1].seek(0)
    out[name] = {"returncode": code, "stderr": files[1].read().decode()}
print(json.dumps(out))
"""


def _limit_memory():  # pragma: no cover (runs in the child)
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))


@pytest.fixture(scope="module")
def refused(tmp_path_factory):
    """Each command's exit status and stderr (types.SimpleNamespace), by name."""
    tmp = tmp_path_factory.mktemp("bad_inputs")
    spec = tmp / "spec.toml"
    spec.write_text('t_end = 2.0\noutputs = ["amplitude:y"]\n[task]\nexample = 1\n[grid]\n'
                    'v = {start = 0.1, stop = 1.0, num = 1000000000}\n')
    commands = {
        "harmonics": ["simulate", "--road", "iso8608:C:n_harmonics=1000000000", "--t-end", "2"],
        "endless": ["simulate", "--road", "csv:/dev/zero"],
        "grid": ["study", str(spec), "--out", str(tmp / "out")],
        "nyquist": ["simulate", "--road", "iso8608:C:n_max=1e6", "--t-end", "2"]}
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("PINMM_DEBUG", None)
    r = subprocess.run([sys.executable, "-c", CHILD, json.dumps(commands), str(TIMEOUT)],
                       cwd=tmp, env=env,
                       capture_output=True, text=True, timeout=TIMEOUT * len(commands),
                       preexec_fn=_limit_memory)
    assert r.returncode == 0, r.stderr[-2000:]
    done = json.loads(r.stdout)
    assert list(done) == list(commands)
    return {"tmp": tmp, **{k: types.SimpleNamespace(**v) for k, v in done.items()}}


def _one_line(r) -> str:
    lines = r.stderr.splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert len(lines) == 1, r.stderr
    return lines[0]


def test_a_billion_harmonics_are_refused_with_the_estimate(refused):
    line = _one_line(refused["harmonics"])
    # the estimate: 1e9 harmonics at BYTES_PER_HARMONIC bytes each
    assert f"{1e9 * BYTES_PER_HARMONIC / 1e9:.3g} GB" in line
    assert "1e+09 harmonics" in line and f"max_harmonics = {MAX_HARMONICS}" in line
    assert "max_harmonics=N" in line


def test_an_endless_profile_file_is_read_up_to_the_limit_only(refused):
    line = _one_line(refused["endless"])
    assert "'/dev/zero'" in line and f"max_bytes = {MAX_PROFILE_BYTES}" in line
    assert "csv:<path>:max_bytes=N" in line


def test_a_one_key_grid_of_a_billion_points_is_refused(refused):
    line = _one_line(refused["grid"])
    assert "1e+09 runs" in line and "grid.v.num = 1000000000" in line
    assert "max_runs = 10000" in line and "--max-runs N" in line
    assert not (refused["tmp"] / "out").exists()


def test_a_band_above_the_nyquist_frequency_is_refused(refused):
    line = _one_line(refused["nyquist"])
    # f = v n_max = 0.3 m/s x 1e6 cycles/m = 3e5 Hz against 1 / (2 x 0.01 s) = 50 Hz
    assert "= 3e+05 Hz" in line and "Nyquist frequency 1 / (2 dt) = 50 Hz" in line
    assert f"dt <= {0.5 / 3e5:.3g} s" in line and "n_max" in line


# --------------------------------------------------------------------- the rule, in process
def test_the_size_rule_counts_and_estimates():
    check_size(10, 10, "speeds", limit_name="max_speeds")  # at the limit: allowed
    check_size(10 ** 400, None, "runs", limit_name="max_runs")  # no limit
    with pytest.raises(pinmm.InputError, match=r"would hold 11 speeds \(n = 11\), about "
                                               r"3.3 kB, more than the limit max_speeds = 10: "
                                               r"raise max_speeds \(command line: --x N\)"):
        check_size(11, 10, "speeds", limit_name="max_speeds", cli="--x N", detail="n = 11",
                   bytes_each=300)
    with pytest.raises(pinmm.InputError, match="inf runs"):
        check_size(10 ** 400, 5, "runs", limit_name="max_runs")
    with pytest.raises(pinmm.InputError, match="max_runs = 0 is invalid"):
        check_size(1, 0, "runs", limit_name="max_runs")


def test_the_sampling_rule():
    check_resolved(50.0, 0.01, "f", "x")  # exactly at Nyquist: allowed
    with pytest.raises(pinmm.InputError, match=r"f = 50.1 Hz, above the sampling's Nyquist "
                                               r"frequency 1 / \(2 dt\) = 50 Hz.*dt <= 0.00998"):
        check_resolved(50.1, 0.01, "f", "x")


def test_iso8608_harmonics_limit_is_raised_by_max_harmonics():
    n = MAX_HARMONICS + 1
    with pytest.raises(pinmm.InputError, match=f"n_harmonics = {n}"):
        ISO8608Road("C", n_harmonics=n)
    r = ISO8608Road("C", n_min=0.05, n_max=10.0, n_harmonics=n, max_harmonics=n)
    assert r.frequencies.size == n
    assert r.dn == pytest.approx(9.95 / n, rel=1e-15)
    # the limit is not the road's identity, but survives a round trip and a pickle
    assert pinmm.road.road_from_dict(r.to_dict()).max_harmonics == n
    assert "max_harmonics" not in ISO8608Road("C").to_dict()
    assert road_from_spec(f"iso8608:C:n_harmonics={n}:max_harmonics={n}").n_harmonics == n


def test_iso8608_band_within_the_sampling_runs():
    # v n_max = 0.5 m/s x 10 cycles/m = 5 Hz < 50 Hz: runs; 0.5 x 101 = 50.5 Hz > 50 Hz: refused
    road_ok = ISO8608Road("C", n_max=10.0)
    r = pinmm.simulate(pinmm.example_task(1), pinmm.Params(v=0.5, v_f=0.5), t_end=0.05,
                       road=road_ok, progress=False)
    assert r.finished
    with pytest.raises(pinmm.InputError, match=r"v n_max = 0.5 m/s x 101 cycles/m = 50.5 Hz"):
        pinmm.simulate(pinmm.example_task(1), pinmm.Params(v=0.5, v_f=0.5), t_end=0.05,
                       road=ISO8608Road("C", n_max=101.0), progress=False)


def test_profile_limits(tmp_path):
    p = tmp_path / "road.csv"
    rows = [f"{0.1 * i - 1.0!r},0.0" for i in range(50)]
    p.write_text("X [m],U [m]\n" + "\n".join(rows) + "\n")
    size = p.stat().st_size
    assert len(MeasuredRoad.from_csv(p).X) == 50
    with pytest.raises(pinmm.InputError, match=f"would hold {size} bytes, more than the limit "
                                               f"max_bytes = {size - 1}"):
        MeasuredRoad.from_csv(p, max_bytes=size - 1)
    assert len(MeasuredRoad.from_csv(p, max_bytes=size).X) == 50
    with pytest.raises(pinmm.InputError, match="would hold 50 samples .*max_samples = 49"):
        MeasuredRoad.from_csv(p, max_samples=49)
    with pytest.raises(pinmm.InputError, match="max_samples = 49"):
        road_from_spec(f"csv:{p}:max_samples=49")
    assert len(road_from_spec(f"csv:{p}:max_samples=50").X) == 50
    assert MAX_PROFILE_SAMPLES >= 1_000_000


def test_a_grid_range_is_refused_before_its_values_exist():
    with pytest.raises(pinmm.InputError, match=r"1e\+12 runs \(grid.k1.num = 1000000000000\)"):
        pinmm.Study(pinmm.example_task(1), grid={"k1": {"start": 1e3, "stop": 2e3,
                                                        "num": 10 ** 12}}, t_end=4.0)
    s = pinmm.Study(pinmm.example_task(1), grid={"k1": {"start": 1e3, "stop": 2e3, "num": 5}},
                    t_end=4.0, max_runs=5)
    assert s.n_runs == 5
