"""pinmm._checks: vectors, scalars and the one rule for output paths."""

import os

import numpy as np
import pytest

import pinmm
from pinmm import InputError, OutputError, PinmmError
from pinmm._checks import as_scalar, as_vector, check_output_path, output_path

Q_UNITS = "[m, m, rad, rad, rad]"


# ------------------------------------------------------------------------------ as_vector
def test_as_vector_passes_a_good_vector_through():
    q = np.array([0.0, 0.01, 0.02, 1.0, 1.4])
    assert as_vector(q, "q", 5) is q
    assert as_vector([0, 0, 0, 1, 2], "q", 5).tolist() == [0.0, 0.0, 0.0, 1.0, 2.0]


@pytest.mark.parametrize("value, given", [
    (None, "got None"),
    ("abc", "got 'abc'"),
    ("12345", "got '12345'"),          # a string is not five numbers, even if it parses as one
    (b"12345", "got b'12345'"),
    ({"x": 1}, "got {'x': 1}"),
    ([[1, 2], [3]], "got [[1, 2], [3]]"),  # ragged
    (3.0, "got the single number 3.0"),
    ([1j, 0, 0, 0, 0], "got [1j, 0, 0, 0, 0]"),
])
def test_as_vector_names_what_was_given_and_what_is_expected(value, given):
    with pytest.raises(InputError) as exc:
        as_vector(value, "q", 5)
    msg = str(exc.value)
    assert msg.startswith(f"q must be an array of 5 numbers {Q_UNITS}, ")
    assert msg.endswith(given)
    assert "shape ()" not in msg


@pytest.mark.parametrize("value, shape", [
    ([[0, 0, 0, 1, 2]], "(1, 5)"),
    (np.zeros((5, 1)), "(5, 1)"),
    ([1.0, 2.0, 3.0], "(3,)"),
    ([], "(0,)"),
])
def test_as_vector_wrong_shape(value, shape):
    with pytest.raises(InputError) as exc:
        as_vector(value, "q", 5)
    msg = str(exc.value)
    assert msg.startswith(f"q must have shape (5,), got shape {shape}: ")
    assert msg.endswith(f"(expected an array of 5 numbers {Q_UNITS})")


@pytest.mark.parametrize("name, size, units", [
    ("qd", 5, "[m/s, m/s, rad/s, rad/s, rad/s]"),
    ("tau", 5, "[N, N, N m, N m, N m]"),
    ("y0", 4, "[m, rad, m/s, rad/s]"),
])
def test_as_vector_units_of_the_usual_names(name, size, units):
    with pytest.raises(InputError) as exc:
        as_vector(None, name, size)
    assert str(exc.value) == f"{name} must be an array of {size} numbers {units}, got None"


def test_as_vector_explicit_units_and_unknown_names():
    with pytest.raises(InputError, match=r"^w must be an array of 3 numbers \[N\], got None$"):
        as_vector(None, "w", 3, units="N")
    with pytest.raises(InputError, match=r"^w must be an array of 3 numbers, got None$"):
        as_vector(None, "w", 3)


def test_as_vector_non_finite_names_the_index():
    with pytest.raises(InputError, match=r"q must be finite.*index \[1, 3\]"):
        as_vector([0, np.nan, 0, np.inf, 0], "q", 5)


def test_model_methods_report_none_clearly(table_model):
    with pytest.raises(InputError, match=rf"^q must be an array of 5 numbers \[m, m, rad, rad, "
                                         r"rad\], got None$"):
        table_model.mass_matrix(None)


def test_as_scalar():
    assert as_scalar("2.5", "t_end") == 2.5
    with pytest.raises(InputError, match="t_end must be a finite number, got None"):
        as_scalar(None, "t_end")
    with pytest.raises(InputError, match="t_end must be finite, got inf"):
        as_scalar(float("inf"), "t_end")
    with pytest.raises(InputError, match="t_end must be finite.*too large"):
        as_scalar(10 ** 400, "t_end")


# ------------------------------------------------------------------------------ output paths
def test_output_path_writes_in_an_existing_folder(tmp_path):
    target = tmp_path / "r.csv"
    with output_path(target, "CSV file") as p:
        p.write_text("x")
    assert target.read_text() == "x"
    assert check_output_path(str(target), "CSV file") == target  # an existing file: fine


def test_a_relative_path_in_the_working_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert check_output_path("r.csv", "CSV file") == tmp_path.joinpath("r.csv").relative_to(
        tmp_path)


@pytest.mark.parametrize("depth", [1, 3])
def test_a_missing_folder_is_refused_and_never_created(tmp_path, depth):
    first = tmp_path / "missing"
    target = first.joinpath(*(["sub"] * (depth - 1)), "r.csv")
    with pytest.raises(OutputError) as exc:
        with output_path(target, "CSV file") as p:
            p.write_text("x")
    msg = str(exc.value)
    assert msg.startswith(f"cannot write the CSV file {str(target)!r}: the folder "
                          f"{str(first)!r} does not exist")
    assert not first.exists()
    assert isinstance(exc.value, OSError) and isinstance(exc.value, PinmmError)


def test_a_file_on_the_way_is_refused(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for target in (blocker / "r.csv", blocker / "sub" / "r.csv"):
        with pytest.raises(OutputError, match=rf"{str(blocker)!r} is a file, not a folder"):
            check_output_path(target, "CSV file")


def test_a_folder_is_not_a_file_name(tmp_path):
    with pytest.raises(OutputError, match="cannot write the JSON file .*: it is a folder"):
        check_output_path(tmp_path, "JSON file")


@pytest.mark.parametrize("path", ["", "   "])
def test_an_empty_path_is_an_input_error(path):
    with pytest.raises(InputError, match="CSV file path .* is empty"):
        check_output_path(path, "CSV file")


def test_a_path_ending_with_a_separator_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="ends with a separator: give a file name"):
        check_output_path(f"{tmp_path}/new/", "CSV file")
    assert not (tmp_path / "new").exists()


def test_pinmm_errors_inside_pass_unchanged(tmp_path):
    with pytest.raises(pinmm.ModelFileNotFoundError, match="inner"):
        with output_path(tmp_path / "r.csv", "CSV file"):
            raise pinmm.ModelFileNotFoundError("inner")


@pytest.mark.parametrize("path", [None, 123, 1.5])
def test_a_non_path_is_an_input_error(path):
    with pytest.raises(InputError, match=rf"the CSV file path {path!r} is invalid"):
        check_output_path(path, "CSV file")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_a_read_only_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="is not writable"):
            check_output_path(ro / "r.csv", "CSV file")
    finally:
        ro.chmod(0o700)


def test_a_failure_while_writing_is_an_output_error(tmp_path):
    with pytest.raises(OutputError, match=r"cannot write the CSV file .*r\.csv.*: disk full"):
        with output_path(tmp_path / "r.csv", "CSV file"):
            raise OSError(28, "disk full")


def test_public_writers_follow_the_rule(tmp_path):
    missing = tmp_path / "nope"
    with pytest.raises(OutputError, match=f"the folder {str(missing)!r} does not exist"):
        pinmm.write_urdf(missing / "m.urdf")
    assert not missing.exists()
    with pytest.raises(InputError, match="empty"):
        pinmm.write_urdf("")
