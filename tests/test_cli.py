"""The pinmm command line."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import pinmm
import pinmm.cli
import pinmm.cli.simulate
from pinmm.cli import main
from pinmm.cli.modes import cli_modes
from pinmm.cli.sweep import DEFAULT_MAX_SPEEDS, failed_speeds
from pinmm.results import SweepResult
from pinmm.simulate import MAX_SAMPLES


def _one_clean_line(err: str) -> str:
    """The stderr of a failed command: exactly one line, no traceback."""
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_info(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "1.592" in out and "2.466" in out and "27 kg" in out


def test_info_with_override(capsys):
    assert main(["info", "--set", "m_B=30"]) == 0
    assert "37 kg" in capsys.readouterr().out


def test_bad_parameter_is_a_clean_error(capsys):
    assert main(["info", "--set", "k1=-3"]) == 2
    err = capsys.readouterr().err
    assert "k1 = -3.0" in err and "Traceback" not in err


def test_simulate_writes_csv_and_json(tmp_path, capsys):
    csv, js = tmp_path / "r.csv", tmp_path / "r.json"
    assert main(["simulate", "--example", "2", "--t-end", "1", "--csv", str(csv),
                 "--json", str(js)]) == 0
    assert csv.read_text().startswith("t [s],")
    d = json.loads(js.read_text())
    assert d["inputs"]["task"]["alpha"] == 0.35 and d["status"] == "finished"
    assert "finished" in capsys.readouterr().out


def test_simulate_stopped_early_exit_status(capsys):
    assert main(["simulate", "--beta", "1.2", "--set", "v_f=0.6", "--t-end", "6"]) == 3
    out = capsys.readouterr().out
    assert "status: " in out and "reach" in out and "finished" not in out.split("status:")[1][:12]


def test_unreachable_task_is_a_clean_error(capsys):
    assert main(["simulate", "--beta", "5"]) == 2
    assert "unreachable" in _one_clean_line(capsys.readouterr().err)


def test_sweep_time(capsys, tmp_path):
    js = tmp_path / "s.json"
    assert main(["sweep", "--speeds", "2", "--v-min", "0.3", "--v-max", "0.5", "--quiet",
                 "--json", str(js)]) == 0
    out = capsys.readouterr().out
    rows = [l for l in out.splitlines() if not l.startswith("#")]
    assert len(rows) == 2 and rows[0].startswith("  0.30000")
    assert json.loads(js.read_text())["method"] == "time"


def test_console_script_module():
    out = subprocess.run([sys.executable, "-m", "pinmm", "--help"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0 and "simulate" in out.stdout


def test_help_imports_no_command_module():
    """``pinmm --help`` builds the command list without importing the commands' modules
    (nor pinmm.simulate, Pinocchio, scipy or matplotlib): they are imported when their
    command is parsed."""
    code = ("import sys, contextlib, io, pinmm.cli\n"
            "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
            "    assert pinmm.cli.main(['--help']) == 0\n"
            "assert 'reproduce' in out.getvalue()\n"
            "print(sorted(m for m in sys.modules if m.startswith(('pinmm.cli.', 'pinmm.simulate',"
            " 'pinocchio', 'scipy', 'matplotlib')) and m != 'pinmm.cli.options'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("command", [c[0] for c in pinmm.cli.COMMANDS])
def test_every_command_help_is_that_of_the_whole_parser(command, capsys):
    """``pinmm COMMAND --help`` (the parser built with that command's options only) prints
    what the parser of every command's options prints for it."""
    assert main([command, "--help"]) == 0
    lazy = capsys.readouterr().out
    whole = pinmm.cli.build_parser()
    with pytest.raises(SystemExit) as exc:
        whole.parse_args([command, "--help"])
    assert exc.value.code == 0
    assert lazy == capsys.readouterr().out
    assert lazy.startswith(f"usage: pinmm {command} ") and "options:" in lazy


def test_top_level_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name, help_, *_ in pinmm.cli.COMMANDS:
        assert f"    {name}" in out and help_.split(" (")[0][:30] in " ".join(out.split())


def test_sweep_reports_speeds_without_an_amplitude(capsys):
    # Example 2 with v_f = v leaves the workspace before a steady window at these speeds
    code = main(["sweep", "--example", "2", "--speeds", "1", "--v-min", "0.9", "--v-max", "0.9",
                 "--quiet"])
    out = capsys.readouterr().out
    assert code == 3 and "no amplitude (nan)" in out and "v = 0.9 m/s" in out
    assert "reach" in out.split("no amplitude (nan):")[1]  # and says why


# ------------------------------------------------------------- 1. the README's linear sweep
def test_readme_linear_sweep_succeeds(capsys):
    assert main(["sweep", "--method", "linear", "--speeds", "1000"]) == 0
    out = capsys.readouterr().out
    rows = [l for l in out.splitlines() if not l.startswith("#")]
    assert len(rows) == 1000
    assert "no amplitude" not in out


def _sweep_result(amplitude_y, status):
    speeds = np.array([0.3, 0.5])
    return SweepResult(speeds=speeds, amplitudes={"y": np.asarray(amplitude_y, float)},
                       interaction=True, method="time", params=pinmm.Params(), status=status)


def test_a_speed_fails_only_without_a_finite_amplitude():
    assert failed_speeds(_sweep_result([0.01, 0.02], ["linear", "linear"])) == []
    assert failed_speeds(_sweep_result([0.01, 0.02], ["finished", "finished"])) == []
    assert failed_speeds(_sweep_result([0.01, np.nan], ["finished", "reach: target left"])) \
        == [(0.5, "reach: target left")]
    # a NaN under a "finished" status still fails, and the reason names the output
    assert failed_speeds(_sweep_result([np.nan, 0.02], ["finished", "finished"])) \
        == [(0.3, "non-finite amplitude of y")]


# ------------------------------------------------------------- 2. one line and exit 2
@pytest.mark.parametrize("argv, words", [
    (["sweep", "--speeds", "-3"], ["--speeds", "'-3'", ">= 1"]),
    (["sweep", "--speeds", "0"], ["--speeds", ">= 1"]),
    (["sweep", "--speeds", "many"], ["--speeds", "not an integer"]),
    (["sweep", "--v-min", "0.5", "--v-max", "0.1", "--quiet"], ["--v-min", "--v-max"]),
    (["sweep", "--v-min", "-1"], ["--v-min", "> 0"]),
    (["simulate", "--t-end", "abc"], ["--t-end", "not a number"]),
    (["simulate", "--t-end", "-1"], ["--t-end", "> 0"]),
    (["simulate", "--dt", "0"], ["--dt", "> 0"]),
    (["simulate", "--dt", "nan"], ["--dt", "finite"]),
    (["simulate", "--max-samples", "0"], ["--max-samples", ">= 1"]),
    (["simulate", "--joints", "shoulder"], ["--joints", "two or three joint names"]),
    (["simulate", "--method", "euler"], ["--method", "invalid choice"]),
    (["info", "--set", "zz=1"], ["unknown parameter(s) ['zz']", "valid names are", "'k1'"]),
    (["info", "--set", "k1"], ["NAME=VALUE"]),
    (["nosuch"], ["invalid choice", "'nosuch'"]),
    ([], ["required"]),
])
def test_errors_are_one_line_and_exit_2(argv, words, capsys):
    assert main(argv) == 2
    line = _one_clean_line(capsys.readouterr().err)
    assert line.startswith("pinmm")
    for w in words:
        assert w in line, (w, line)


def test_too_many_speeds_are_refused_before_allocating(capsys):
    assert main(["sweep", "--method", "linear", "--speeds", "100000000"]) == 2
    line = _one_clean_line(capsys.readouterr().err)
    assert "100000000" in line and str(DEFAULT_MAX_SPEEDS) in line and "--max-speeds" in line


def test_max_speeds_raises_the_limit(capsys):
    assert main(["sweep", "--method", "linear", "--speeds", "3", "--max-speeds", "2"]) == 2
    assert "3 speeds (--speeds 3), more than the limit --max-speeds = 2" in \
        _one_clean_line(capsys.readouterr().err)
    assert main(["sweep", "--method", "linear", "--speeds", "3", "--max-speeds", "3"]) == 0


def test_huge_t_end_is_a_clean_error(capsys):
    # used to be an OverflowError traceback from inside simulate
    assert main(["simulate", "--t-end", "1e308"]) == 2
    line = _one_clean_line(capsys.readouterr().err)
    assert "t_end" in line or "samples" in line


def test_a_usage_error_from_the_console_is_one_line():
    out = subprocess.run([sys.executable, "-m", "pinmm", "sweep", "--speeds", "-3"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stdout == ""
    assert "--speeds" in _one_clean_line(out.stderr)


def _explode(args):
    raise ZeroDivisionError("division by zero in a command")


def test_an_unexpected_exception_is_an_internal_error(monkeypatch, capsys):
    monkeypatch.setattr(pinmm.cli, "cli_info", _explode)
    monkeypatch.delenv("PINMM_DEBUG", raising=False)
    assert main(["info"]) == 1
    line = _one_clean_line(capsys.readouterr().err)
    assert line == ("pinmm info: error: ZeroDivisionError: division by zero in a command "
                    "(internal error; please report)")


def test_pinmm_debug_shows_the_traceback(monkeypatch, capsys):
    monkeypatch.setattr(pinmm.cli, "cli_info", _explode)
    monkeypatch.setenv("PINMM_DEBUG", "1")
    assert main(["info"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "_explode" in err and err.rstrip().endswith(
        "(internal error; please report)")
    monkeypatch.setattr(pinmm.cli, "cli_info", lambda args: pinmm.Params(k1=-1))
    assert main(["info"]) == 2
    assert "Traceback" in capsys.readouterr().err


def test_interrupt_exit_status(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(pinmm.cli, "cli_info", interrupted)
    assert main(["info"]) == 130
    assert _one_clean_line(capsys.readouterr().err) == "pinmm info: interrupted"


# ------------------------------------------------------------- 3. runs of bounded size
def test_max_samples_is_passed_to_simulate(monkeypatch, capsys):
    seen = {}

    def fake(task, params, **kwargs):
        seen.update(kwargs)
        raise pinmm.InputError("stopped by the test")
    monkeypatch.setattr(pinmm.cli.simulate, "simulate", fake)
    assert main(["simulate", "--max-samples", "1234"]) == 2
    assert seen["max_samples"] == 1234
    assert main(["simulate"]) == 2
    assert seen["max_samples"] == MAX_SAMPLES  # simulate's own default
    assert seen["progress"] is True
    assert main(["simulate", "--quiet"]) == 2 and seen["progress"] is False
    capsys.readouterr()


@pytest.mark.parametrize("argv", [["--t-end", "1", "--dt", "1e-7"], ["--t-end", "1e6"],
                                  ["--t-end", "1", "--max-samples", "50"]])
def test_runs_above_max_samples_are_refused(argv, capsys):
    assert main(["simulate", *argv]) == 2
    assert "samples" in _one_clean_line(capsys.readouterr().err)


# ------------------------------------------------------------- 4. output paths
@pytest.mark.parametrize("argv, what", [
    (["simulate", "--t-end", "0.1", "--csv"], "CSV file"),
    (["simulate", "--t-end", "0.1", "--json"], "JSON file"),
    (["sweep", "--method", "linear", "--speeds", "2", "--json"], "JSON file"),
    (["modes", "--json"], "JSON file"),
    (["urdf", "--out"], "URDF file"),
])
def test_a_missing_output_folder_is_refused_not_created(argv, what, tmp_path, capsys):
    missing = tmp_path / "missing"
    target = missing / "deeper" / "x.out"
    assert main([*argv, str(target)]) == 2
    line = _one_clean_line(capsys.readouterr().err)
    assert what in line and str(target) in line
    assert f"the folder {str(missing)!r} does not exist" in line
    assert not missing.exists()


@pytest.mark.parametrize("argv", [["simulate", "--t-end", "0.1", "--csv", ""],
                                  ["simulate", "--t-end", "0.1", "--json", " "],
                                  ["sweep", "--method", "linear", "--speeds", "2", "--json", ""],
                                  ["modes", "--json", ""], ["urdf", "--out", ""]])
def test_an_empty_output_path_is_an_input_error(argv, capsys):
    assert main(argv) == 2
    assert "is empty" in _one_clean_line(capsys.readouterr().err)


def test_an_output_path_that_is_a_folder(tmp_path, capsys):
    assert main(["simulate", "--t-end", "0.1", "--csv", str(tmp_path)]) == 2
    assert "it is a folder" in _one_clean_line(capsys.readouterr().err)


def test_output_files_in_existing_folders(tmp_path, capsys):
    urdf, modes_json = tmp_path / "m.urdf", tmp_path / "modes.json"
    assert main(["urdf", "--out", str(urdf)]) == 0
    assert urdf.read_text() == pinmm.generate_urdf()
    assert main(["modes", "--json", str(modes_json)]) == 0
    d = json.loads(modes_json.read_text())
    assert d["vehicle_alone"] == json.loads(json.dumps(pinmm.modes().to_dict()))


def test_modes_beta_is_the_level_line_y_beta(tmp_path):
    """``pinmm modes --beta B`` linearises about the level line Y = B (the example's slope,
    0): its coupled modes are pinmm.modes' for StraightLine(0, B) at v_f = v."""
    out = tmp_path / "modes.json"
    assert main(["modes", "--beta", "1.05", "--json", str(out)]) == 0
    p = pinmm.Params()
    ref = pinmm.modes(pinmm.StraightLine(0.0, 1.05).with_speed(p.v), p, interaction=True)
    assert json.loads(out.read_text())["coupled"] == json.loads(json.dumps(ref.to_dict()))
    assert json.loads(out.read_text())["coupled"] != json.loads(json.dumps(pinmm.modes(
        pinmm.example_task(1).with_speed(p.v), p, interaction=True).to_dict()))


# ------------------------------------------------------------- 5. --dt help
def _option_help(help_text: str, option: str) -> str:
    """The help of one option in an argparse --help text, as one line."""
    lines = help_text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.lstrip().startswith(option + " "))
    end = next((i for i in range(start + 1, len(lines)) if lines[i].lstrip().startswith("-")),
               len(lines))
    return " ".join(" ".join(lines[start:end]).split())


def test_dt_help_says_sampling_and_paper_step(capsys):
    assert main(["simulate", "--help"]) == 0
    dt_help = _option_help(capsys.readouterr().out, "--dt")
    assert "output sampling interval [s]" in dt_help
    assert "for --method paper also that method's fixed integration step" in dt_help


# ------------------------------------------------------------- 7. the modes command
def test_modes_command_lives_in_the_cli(monkeypatch, capsys):
    # the command needs nothing of pinmm.linear but its public analysis functions
    for name in ("add_modes_arguments", "cli_modes"):
        monkeypatch.delattr(pinmm.linear, name, raising=False)
    assert pinmm.cli.cli_modes is cli_modes
    assert main(["modes"]) == 0
    assert "vehicle alone" in capsys.readouterr().out


def test_modes_command(capsys):
    assert main(["modes"]) == 0
    out = capsys.readouterr().out
    alone = pinmm.modes()
    coupled = pinmm.modes(pinmm.example_task(1).with_speed(pinmm.Params().v), pinmm.Params())
    assert alone.table() in out and coupled.table() in out
    assert main(["modes", "--example", "2"]) == 2  # not level: cannot be linearised
    assert "alpha" in _one_clean_line(capsys.readouterr().err)


def test_modes_options_and_json(tmp_path, capsys):
    out = tmp_path / "modes.json"
    assert main(["modes", "--elbow", "-1", "--set", "k1=1500", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "vehicle alone" in text and "with interaction, elbow -1" in text
    data = json.loads(out.read_text())
    p = pinmm.Params(k1=1500.0)
    assert data["params"] == p.to_dict() and data["elbow"] == -1
    # the file holds exactly what the API gives for the same inputs
    assert data["coupled"] == json.loads(json.dumps(
        pinmm.modes(pinmm.example_task(1).with_speed(p.v), p, elbow=-1).to_dict()))


# ------------------------------------------------------------- 8. a user's URDF with other names
def _renamed_urdf(tmp_path):
    """The generated URDF with the joints theta1, theta2 renamed shoulder, elbow and the
    end-effector link (and the joint attaching it) renamed tool0 (every quoted name)."""
    text = pinmm.generate_urdf()
    for old, new in (('"theta1"', '"shoulder"'), ('"theta2"', '"elbow"'),
                     ('"end_effector"', '"tool0"'), ('"end_effector_joint"', '"tool0_joint"')):
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "renamed.urdf"
    path.write_text(text)
    return path


def test_info_with_a_given_urdf(tmp_path, capsys):
    path = tmp_path / "same.urdf"
    path.write_text(pinmm.generate_urdf())
    assert main(["info", "--urdf", str(path)]) == 0
    assert f"URDF: {path}" in capsys.readouterr().out
    assert main(["info", "--urdf", str(tmp_path / "none.urdf")]) == 2
    assert "none.urdf" in _one_clean_line(capsys.readouterr().err)


def test_simulate_with_a_renamed_urdf(tmp_path, capsys):
    path = _renamed_urdf(tmp_path)
    names = ["--urdf", str(path), "--joints", "shoulder,elbow", "--end-effector", "tool0"]
    assert main(["info", *names]) == 0
    assert "'shoulder', 'elbow'" in capsys.readouterr().out
    ref, js = tmp_path / "ref.json", tmp_path / "renamed.json"
    assert main(["simulate", "--t-end", "0.5", "--json", str(ref)]) == 0
    assert main(["simulate", "--t-end", "0.5", "--json", str(js), *names]) == 0
    a, b = json.loads(ref.read_text())["arrays"], json.loads(js.read_text())["arrays"]
    for key in ("y", "psi", "theta1", "theta2", "tau1", "tau2"):
        # the same model: the runs agree to the integrator's relative tolerance (1e-9)
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-12, err_msg=key)
    # the default names do not exist in the renamed file: a clean ModelError
    assert main(["simulate", "--t-end", "0.5", "--urdf", str(path)]) == 2
    assert "theta1" in _one_clean_line(capsys.readouterr().err)


def test_simulate_road_and_contact_options(tmp_path, capsys):
    path = tmp_path / "profile.csv"
    X = np.linspace(-0.5, 2.0, 101)
    path.write_text("X,U\n" + "".join(f"{x!r},{0.01 * math.sin(3 * x)!r}\n" for x in X.tolist()))
    assert main(["simulate", "--t-end", "2", "--road", f"csv:{path}", "--quiet",
                 "--json", str(tmp_path / "r.json")]) == 0
    out = capsys.readouterr().out
    assert "measured road profile" in out and "contact: unilateral" in out
    r = pinmm.SimulationResult.from_json(tmp_path / "r.json")
    ref = pinmm.simulate(pinmm.example_task(1), t_end=2.0,
                         road=pinmm.road.MeasuredRoad.from_csv(path))
    np.testing.assert_array_equal(r.y, ref.y)
    assert main(["simulate", "--t-end", "2", "--road", "iso8608:B:seed=3", "--quiet"]) == 0
    assert "ISO 8608 class B" in capsys.readouterr().out
    # a profile too short for the run: one line naming the distances
    assert main(["simulate", "--t-end", "5", "--road", f"csv:{path}"]) == 2
    err = capsys.readouterr().err
    # the front wheel reaches v t_end + a - b = 0.3 x 5 + 1 - 0.4 = 2.1 m at t_end = 5 s;
    # the profile ends at X = 2 m, reached at t = (2 - 0.6) / 0.3 = 4.667 s
    assert "front wheel reaches X = v t_end + a - b = 2.1 m at t_end = 5 s" in err
    assert "at X = 2 m: shorten t_end to <= 4.66667 s" in err
    assert len(err.strip().splitlines()) == 1


def test_contact_violation_is_said_first_and_exits_0(capsys):
    code = main(["simulate", "--t-end", "2", "--set", "U0=0.2", "--contact", "bilateral",
                 "--quiet"])
    out = capsys.readouterr().out
    assert code == 0
    assert out.splitlines()[0].startswith("WARNING: the wheel loads went negative")
    assert "--contact unilateral" in out.splitlines()[0]
    assert "status: contact_violated" in out
    code = main(["simulate", "--t-end", "2", "--set", "U0=0.2", "--quiet"])
    out = capsys.readouterr().out
    assert code == 0 and "contact events" in out and "WARNING" not in out


def test_simulate_with_a_controller_from_the_command_line(capsys):
    assert main(["simulate", "--t-end", "3", "--controller", "computed-torque:kinematic",
                 "--kp", "400", "--kd", "40", "--torque-limit", "12,9", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "controller: computed torque (kinematic base), kp = 400 1/s^2" in out
    assert "torque limits (12.0, 9.0) N m" in out and "end-effector error" in out
    ref = pinmm.simulate(pinmm.example_task(1), t_end=3.0, torque_limits=(12.0, 9.0),
                         controller=pinmm.control.ComputedTorque(400, 40, base="kinematic"))
    err = ref.tracking_error()
    assert f"RMS {err['rms']:.4g} m" in out
    assert main(["simulate", "--t-end", "1", "--controller", "pd-gravity", "--kp", "500,400",
                 "--kd", "50", "--quiet"]) == 0
    assert "kp = (500, 400) N m/rad, kd = 50 N m s/rad" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["--controller", "pd-gravity", "--kp", "500"], "needs --kp and --kd"),
    (["--kp", "5"], "--kp and --kd need --controller"),
    (["--controller", "pd-gravity", "--kp", "a", "--kd", "1"], "--kp 'a' is invalid"),
    (["--controller", "pd-gravity", "--kp", "1", "--kd", "1", "--torque-limit", "3"],
     "--torque-limit '3' is invalid: give two values"),
    (["--controller", "pd-gravity", "--kp", "-1", "--kd", "1"], "kp"),
    (["--controller", "unknown"], "invalid choice"),
])
def test_controller_options_errors_are_one_line(argv, match, capsys):
    assert main(["simulate", "--t-end", "1"] + argv) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1


# ----------------------------------------------------------------------- issue 20: messages
@pytest.mark.parametrize("assignment, field", [("a=1e308", "a"), ("I_G=1e308", "I_G"),
                                                ("c=1e308", "c"), ("c2=1e308", "c2"),
                                                ("k1=1e308", "k1")])
def test_huge_set_values_are_one_line_naming_the_field(assignment, field, capsys):
    import warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["simulate", "--set", assignment, "--t-end", "1", "--quiet"]) == 2
    line = _one_clean_line(capsys.readouterr().err)
    assert line.startswith(f"pinmm simulate: error: {field} = 1e+308 [")
    bound = pinmm.Params.bounds()[field]
    assert f"{bound:g} {pinmm.Params.units()[field]}, the physical bound" in line
    assert caught == []


@pytest.mark.parametrize("controller, unit, freq", [
    ("computed-torque:coupled", "1/s^2", math.sqrt(1e308) / (2 * math.pi)),
    # the elbow link's inertia about its joint: m2 (l2 / 2)^2 = 3 x 0.35^2 kg m^2
    ("pd-gravity", "N m/rad", math.sqrt(1e308) / math.sqrt(3 * 0.35 ** 2) / (2 * math.pi))])
def test_a_gain_beyond_the_sampling_is_blamed_on_the_gain(controller, unit, freq, capsys):
    """--kp 1e308 used to run 60 s and be blamed on 'window = 0.0 s'."""
    assert main(["simulate", "--controller", controller, "--kp", "1e308", "--kd", "1",
                 "--t-end", "1", "--quiet"]) == 2
    line = _one_clean_line(capsys.readouterr().err)
    assert f"--kp 1e+308 {unit} (joint 1)" in line and f"= {freq:.4g} Hz" in line
    assert "Nyquist frequency 1 / (2 dt) = 50 Hz" in line and "a lower --kp" in line


def test_a_run_stopped_at_its_first_sample_has_no_tracking_error(monkeypatch, tmp_path,
                                                                 capsys):
    """A controlled run that stops at t = 0 (an integrator failure) used to be blamed on
    'window = 0.0 s'."""
    real = pinmm.cli.simulate.simulate

    def stopped(*args, **kwargs):  # the run cut to its first sample, as a failed one is
        real(*args, **{**kwargs, "t_end": 0.02}).to_json(tmp_path / "r.json")
        d = json.loads((tmp_path / "r.json").read_text())
        d["arrays"] = {k: v[:1] for k, v in d["arrays"].items()}
        d["status"], d["message"] = "integrator failed", "LSODA failed at t = 1e-08 s"
        (tmp_path / "r.json").write_text(json.dumps(d))
        return pinmm.SimulationResult.from_json(tmp_path / "r.json")

    monkeypatch.setattr(pinmm.cli.simulate, "simulate", stopped)
    assert main(["simulate", "--controller", "pd-gravity", "--kp", "10", "--kd", "1",
                 "--quiet"]) == 3
    captured = capsys.readouterr()
    assert "no tracking error: the run stopped at t = 0 s" in captured.out
    assert "status: integrator failed (LSODA failed" in captured.out
    assert captured.err == ""


def test_a_negative_torque_limit_is_read_then_refused(capsys):
    """--torque-limit -1,5 used to be argparse's 'expected one argument'."""
    argv = ["simulate", "--t-end", "1", "--controller", "pd-gravity", "--kp", "10", "--kd", "1",
            "--quiet", "--torque-limit"]
    assert main(argv + ["-1,5"]) == 2
    line = _one_clean_line(capsys.readouterr().err)
    assert "--torque-limit '-1,5' is invalid: T1 = -1 N m must be finite and > 0" in line
    assert main(argv + ["5,-0.5"]) == 2
    assert "T2 = -0.5 N m" in _one_clean_line(capsys.readouterr().err)
    assert main(argv + ["5,4"]) == 0
    assert "torque limits (5.0, 4.0) N m" in capsys.readouterr().out
    # a negative gain goes through argparse the same way, then the controller names it
    assert main(["simulate", "--t-end", "1", "--controller", "pd-gravity", "--kp", "-1,2",
                 "--kd", "1", "--quiet"]) == 2
    assert "kp" in _one_clean_line(capsys.readouterr().err)


def test_the_same_output_path_twice_is_refused(tmp_path, capsys):
    """--csv x --json x used to overwrite one output with the other."""
    x = tmp_path / "x"
    assert main(["simulate", "--t-end", "0.1", "--csv", str(x), "--json",
                 str(tmp_path / "." / "x"), "--quiet"]) == 2
    line = _one_clean_line(capsys.readouterr().err)
    assert "--csv and --json name the same file" in line
    assert not x.exists()
    assert main(["simulate", "--t-end", "0.1", "--csv", str(x), "--json", str(tmp_path / "y"),
                 "--quiet"]) == 0
    assert x.read_text().startswith("t [s]") and json.loads((tmp_path / "y").read_text())


class _ClosedPipe:
    """A stdout whose reader has gone: every write raises BrokenPipeError."""

    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self):
        raise BrokenPipeError(32, "Broken pipe")


@pytest.mark.parametrize("argv", [["simulate", "--t-end", "0.2", "--quiet"],
                                  ["sweep", "--method", "linear", "--speeds", "3", "--quiet"]])
def test_a_closed_stdout_exits_141_quietly(argv, monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdout", _ClosedPipe())
    assert main(argv) == pinmm.cli.EXIT_BROKEN_PIPE == 141
    assert capsys.readouterr().err == ""


def test_head_on_sweep_is_a_quiet_exit(tmp_path):
    """`pinmm sweep | head -1` used to print 'error: [Errno 32] Broken pipe' and exit 2."""
    root = str(__import__("pathlib").Path(__file__).resolve().parent.parent)
    env = dict(__import__("os").environ, PYTHONPATH=root)
    proc = subprocess.Popen([sys.executable, "-m", "pinmm", "sweep", "--method", "linear",
                             "--speeds", "3000", "--quiet"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, cwd=tmp_path)
    first = proc.stdout.readline()
    proc.stdout.close()  # as head does after one line
    err = proc.stderr.read()
    proc.wait(timeout=60)
    assert first.startswith(b"# sweep: method linear")
    assert proc.returncode == 141 and err == b""


def test_simulate_summary_prints_units_from_the_registry(capsys):
    """The summary used to print no units, and psi in rad where sweep prints degrees."""
    assert main(["simulate", "--t-end", "1", "--quiet"]) == 0
    out = capsys.readouterr().out
    r = pinmm.simulate(pinmm.example_task(1), t_end=1.0, progress=False)
    for name in pinmm.cli.simulate.SUMMARY:
        sig = pinmm.signals.SIGNALS[name]
        (line,) = [ln for ln in out.splitlines() if ln.split()[:1] == [name]]
        assert f"{name} [{sig.display_unit}]" in line
        values = np.asarray(getattr(r, name))
        scale = 180 / math.pi if sig.display_unit == "deg" else 1.0
        assert f"min {scale * values.min(): .6g}" in line
        assert f"max {scale * values.max(): .6g}" in line
    assert "psi [deg]" in out and "smallest wheel-load margin" in out and "[-] at t" in out


def test_sweep_header_lists_only_what_its_table_shows(capsys):
    """The header used to list outputs (N1, N2, ee_error) its table does not show."""
    assert main(["sweep", "--method", "linear", "--speeds", "2", "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    shown = [c.split(" [")[0] for c in lines[1].lstrip("# ").split("  ")[1:]]
    # the paper's arm has no third joint (theta3, tau3 are an --arm's of 3 joints)
    assert shown == [k for k in pinmm.cli.sweep.COLUMNS if k not in ("theta3", "tau3")]
    assert "psi [deg]" in lines[1]  # the same unit as simulate's summary
    for name in ("N1", "N2", "ee_error"):
        assert name not in lines[0] and name not in lines[1]
    assert "of y, psi, theta1, theta2, tau1, tau2;" in lines[0]


def test_info_labels_the_wheel_loads_of_the_vehicle_alone(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    p = pinmm.Params()
    n1, n2 = p.m_B * p.g * (p.a - p.b) / p.a, p.m_B * p.g * p.b / p.a  # lever rule
    assert f"total mass (vehicle and arm): {p.m_B + p.m1 + p.m2:g} kg" in out
    (line,) = [ln for ln in out.splitlines() if "static wheel loads" in ln]
    assert "of the vehicle alone" in line and f"m_B g = {p.m_B * p.g:.4g} N" in line
    assert f"N1 = {n1:.4g} N, N2 = {n2:.4g} N" in line
