"""Every error is a TcpcalError subclass with the CLI's message and its context as attributes."""

import numpy as np
import pytest

import tcpcal
from conftest import DATA

SUBCLASSES = {
    "io": tcpcal.FileError,
    "table": tcpcal.InputError,
    "config": tcpcal.ConfigError,
    "usage": tcpcal.UsageError,
    "degenerate": tcpcal.DegenerateError,
    "not_converged": tcpcal.NotConvergedError,
    "pose": tcpcal.PoseError,
    "cancelled": tcpcal.CancelledError,
}


@pytest.mark.parametrize("kind", sorted(SUBCLASSES))
def test_every_error_variant_maps_to_its_class(kind):
    from tcpcal import _tcpcal

    with pytest.raises(SUBCLASSES[kind]) as e:
        _tcpcal._raise_error(kind)
    assert isinstance(e.value, tcpcal.TcpcalError)
    v = e.value
    if kind == "io":
        assert (v.path, v.action) == ("missing.csv", "cannot read")
    elif kind == "table":
        assert (v.file, v.line, v.column) == ("t.csv", 7, "x_mm")
        assert str(v) == "t.csv:7: column `x_mm`: empty value"
    elif kind == "config":
        assert (v.file, v.key) == ("s.toml", "study.trials")
        assert str(v) == "s.toml: key `study.trials`: must be positive"
    elif kind == "usage":
        assert (v.flag, v.argument) == ("--sphere-radius-mm", "sphere_radius_mm")
    elif kind in ("degenerate", "not_converged"):
        assert (v.stylus, v.group, v.line) == ("main", "2", 14)
        if kind == "not_converged":
            assert (v.solver, v.iterations) == ("Jacobi iteration", 100)
    elif kind == "pose":
        assert v.pose == "orientation 2"


def test_a_missing_file_is_a_file_error(cli, tmp_path):
    path = tmp_path / "missing.csv"
    with pytest.raises(tcpcal.FileError) as e:
        tcpcal.read_touch_log(path)
    assert e.value.path == str(path)
    assert str(e.value) in cli.run("calibrate", path, check=False).stderr


def test_a_malformed_log_names_file_line_and_column(cli, tmp_path):
    path = tmp_path / "bad.csv"
    text = (DATA / "paper-table1-exact.csv").read_text().splitlines()
    cells = text[4].split(",")  # line 5 of the file
    cells[3] = "abc"  # x_mm
    text[4] = ",".join(cells)
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(tcpcal.InputError) as e:
        tcpcal.read_touch_log(path)
    assert (e.value.file, e.value.line, e.value.column) == (str(path), 5, "x_mm")
    done = cli.run("calibrate", path, check=False)
    assert done.returncode == 2 and str(e.value) in done.stderr


def test_a_bad_scenario_key_is_a_config_error(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text((DATA.parent.parent / "scenarios" / "exact.toml").read_text() + "\n[bogus]\nx = 1\n")
    with pytest.raises(tcpcal.ConfigError) as e:
        tcpcal.run_study(path, trials=1)
    assert e.value.file == str(path) and "bogus" in str(e.value)


def test_bad_arguments_are_usage_errors():
    log = tcpcal.read_touch_log(DATA / "paper-table1-exact.csv")
    for kwargs, argument in [
        (dict(sphere_radius_mm=-1.0), "sphere_radius_mm"),
        (dict(method="nonsense"), "method"),
        (dict(sphere_fit="nonsense"), "sphere_fit"),
        (dict(ball_radius_mm={"nobody": 1.0}), "ball_radius_mm"),
        (dict(exclude=[1]), "exclude"),
    ]:
        with pytest.raises(tcpcal.UsageError) as e:
            tcpcal.calibrate(log, **kwargs)
        assert e.value.argument == argument, kwargs
    with pytest.raises(tcpcal.UsageError) as e:
        tcpcal.TouchLog.from_arrays("main", 1, position_mm=np.zeros((2, 2)), rotation=np.eye(3))
    assert e.value.argument == "position_mm"
    with pytest.raises(tcpcal.UsageError):
        tcpcal.run_study(DATA.parent.parent / "scenarios" / "exact.toml", trials=0)


def test_a_usage_error_has_the_cli_message(cli, in_repo):
    path = "tests/data/paper-table1-exact.csv"
    with pytest.raises(tcpcal.UsageError) as e:
        tcpcal.calibrate(tcpcal.read_touch_log(path), exclude=[1, 2])
    done = cli.run("calibrate", path, "--exclude", "1,2", check=False)
    assert done.returncode == 2 and str(e.value) in done.stderr


def test_bad_values_from_arrays_name_the_row_and_column():
    p = np.array([[0.0, 0.0, 500.0], [0.0, np.nan, 500.0]])
    with pytest.raises(tcpcal.InputError) as e:
        tcpcal.TouchLog.from_arrays("main", 1, position_mm=p, orientation=np.zeros((2, 3)))
    assert (e.value.file, e.value.line, e.value.column) == (None, 2, "position_mm")
    q = np.array([[1.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0]])
    with pytest.raises(tcpcal.InputError) as e:
        tcpcal.TouchLog.from_arrays("main", 1, position_mm=np.zeros((2, 3)), orientation=q, orientation_format="quaternion")
    assert e.value.line == 2 and "norm" in str(e.value)
    with pytest.raises(tcpcal.InputError) as e:
        tcpcal.TouchLog.from_arrays("main", 1, position_mm=np.zeros((1, 3)), rotation=np.ones((1, 3, 3)))
    assert e.value.column == "rotation"


def test_one_orientation_is_a_degenerate_error(cli, tmp_path):
    lines = (DATA / "paper-table1-exact.csv").read_text().splitlines()
    path = tmp_path / "same.csv"
    # Groups 1 and 3 only: the same flange rotation twice.
    path.write_text("\n".join(lines[:8] + lines[13:18]) + "\n")
    with pytest.raises(tcpcal.DegenerateError) as e:
        tcpcal.calibrate(tcpcal.read_touch_log(path))
    assert (e.value.stylus, e.value.group) == ("main", None)
    done = cli.run("calibrate", path, check=False)
    assert done.returncode == 2 and str(e.value) in done.stderr


def test_too_few_touches_in_a_group_is_an_input_error_naming_the_group(tmp_path):
    lines = (DATA / "paper-table1-exact.csv").read_text().splitlines()
    path = tmp_path / "short.csv"
    path.write_text("\n".join(lines[:6]) + "\n")
    with pytest.raises(tcpcal.InputError) as e:
        tcpcal.calibrate(tcpcal.read_touch_log(path))
    assert (e.value.line, e.value.column) == (4, "group") and "group `1`" in str(e.value)


def test_an_unreachable_pose_is_a_pose_error():
    robot = tcpcal.Robot.load("ur10e")
    with pytest.raises(tcpcal.PoseError) as e:
        robot.ik(position_mm=[5000.0, 0.0, 0.0], abc_deg=[0.0, 0.0, 180.0])
    assert "5000.000" in e.value.pose
