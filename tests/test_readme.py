"""The README's Python example runs as written, and its two fresh-machine commands exist."""

import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_readme_python_example_runs(tmp_path, monkeypatch):
    import matplotlib
    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    code = re.search(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S).group(1)
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)
    assert (tmp_path / "ex1.csv").stat().st_size > 1000
    assert (tmp_path / "ex1.html").stat().st_size > 100_000
    assert ns["r"].finished and ns["s"].speeds.size == 1000
    # what the comments say is true
    assert 0.003 < ns["s"].amplitudes["y"].max() < 0.1          # metres, not millimetres
    assert ns["s"].status == ["finished"] * 1000
    r2 = ns["r2"]
    assert r2.status == "impasse" and round(r2.stop_time, 4) == 10.9085
    assert round(float(r2.servo.margin[-1]), 3) == 0.045
    assert ns["rough"].contact.events and 2.0 < ns["rough"].contact.airborne_time[0] < 2.5
    assert ns["rr"].rms["y"].shape == (50,) and ns["rr"].lift_off_probability.max() < 1e-3
    assert 1e-4 < ns["ct"].tracking_error()["rms"] < 1e-2 and ns["ct"].controller.limited
    assert len(ns["df"]) == 4 and set(ns["df"]["status"]) == {"finished"}
    assert (tmp_path / "study.csv").stat().st_size > 100
    assert [round(f, 3) for f in ns["pinmm"].modes().natural_frequencies] == [1.592, 2.466]
    assert [round(f, 3) for f in ns["pinmm"].modes(ns["pinmm"].example_task(1))
            .natural_frequencies] == [1.44, 2.301]


@pytest.mark.slow
def test_readme_real_arm_example_runs():
    """The second Python block: a UR5 from example-robot-data (the robots extra)."""
    from importlib import metadata
    try:
        metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install 'pinmm[robots]')")
    code = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)[1]
    ns: dict = {}
    exec(compile(code, "README.md (real arm)", "exec"), ns)
    ur5, mm, q, tau = ns["ur5"], ns["mm"], ns["q"], ns["tau"]
    # what the comments say is true
    assert ur5.effort_limits == (150.0, 150.0, 28.0) and round(ur5.mass, 2) == 20.99
    assert np.allclose(mm.end_effector(q), (0.6, 0.75), rtol=0, atol=1e-12)
    assert abs(mm.tool_angle(q)) < 1e-12 and round(float(tau[0]), 1) == -46.1
    r, c = ns["r"], ns["c"]
    assert r.status == "finished" and r.q.shape == (301, 6)
    assert round(float(abs(r.tau1).max()), 1) == 15.2 and abs(r.arm.tau3).max() < 1e-12
    assert abs(r.arm.tool_angle_error).max() < 1e-12 and r.ee_error.max() < 1e-12
    # under the controller: the errors the comments give, and the URDF's limits applied
    assert c.status == "finished" and list(c.controller.torque_limits) == [150, 150, 28]
    assert round(float(abs(c.arm.tool_angle_error).max()), 6) == 7.0e-5
    assert round(float(c.ee_error.max()), 5) == 0.00095
    f = ns["pinmm"].modes(ns["tray"], model=ns["mm"]).natural_frequencies
    assert np.round(f, 2).tolist() == [1.99, 2.92]


def test_readme_says_the_viewer_serves_until_ctrl_c_and_the_cli_help_agrees(capsys):
    from pinmm.cli import main
    text = (ROOT / "README.md").read_text()
    assert "until Ctrl-C" in text
    try:
        code = main(["view", "--help"])
    except SystemExit as exc:
        code = exc.code
    assert code == 0 and "until Ctrl-C" in capsys.readouterr().out


def test_readme_names_exactly_two_fresh_machine_commands_and_ci_runs_the_test_one():
    text = (ROOT / "README.md").read_text()
    section = text.split("## On a fresh machine", 1)[1].split("\n## ", 1)[0]
    commands = [l.strip() for l in section.splitlines() if l.startswith("    ")]
    assert commands == ["bash tools/reproduce.sh", "bash tools/test.sh"]
    assert "bash tools/test.sh" in (ROOT / ".ci" / "run").read_text()
    assert "pinmm reproduce" in (ROOT / "tools" / "reproduce.sh").read_text()
