"""The pinmm command line."""

import json
import subprocess
import sys


from pinmm.cli import main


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
    assert "unreachable" in capsys.readouterr().err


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


def test_unwritable_output_is_a_clean_error(capsys, tmp_path):
    assert main(["sweep", "--method", "linear", "--speeds", "2", "--json",
                 "/nonexistent-dir/x.json"]) == 2
    err = capsys.readouterr().err
    assert "cannot write '/nonexistent-dir/x.json'" in err and "Traceback" not in err


def test_sweep_reports_speeds_without_an_amplitude(capsys):
    # Example 2 with v_f = v leaves the workspace before a steady window at these speeds
    code = main(["sweep", "--example", "2", "--speeds", "1", "--v-min", "0.9", "--v-max", "0.9",
                 "--quiet"])
    out = capsys.readouterr().out
    assert code == 3 and "no amplitude (nan)" in out and "v = 0.9 m/s" in out
