"""calibrate(): the same TCPs and JSON as `tcpcal calibrate --json`, and arrays in and out."""

import json

import numpy as np
import pytest

import tcpcal
from conftest import DATA, REFERENCE_LOGS


def rel(name):
    return f"tests/data/{name}.csv"


@pytest.mark.parametrize("name", REFERENCE_LOGS)
@pytest.mark.parametrize("method", ["joint", "virtual-reference", "stacked"])
def test_reference_logs_give_the_cli_tcps_and_json(cli, in_repo, name, method):
    want = cli.json("calibrate", rel(name), "--json", "--method", method)
    got = tcpcal.calibrate(tcpcal.read_touch_log(rel(name)), method=method)
    assert got.styli == [s["name"] for s in want["styli"]]
    want_tcp = np.array([s["tcp_mm"] for s in want["styli"]])
    assert np.max(np.abs(got.tcp_mm - want_tcp)) <= 1e-12
    assert got.to_dict() == want
    assert json.loads(got.to_json()) == want


def test_flags_match_the_cli(cli, in_repo):
    name = rel("three-styli-noisy-abc")
    log = tcpcal.read_touch_log(name)
    line = int(log.line[3])
    want = cli.json(
        "calibrate", name, "--json", "--radius", "nominal", "--ball-radius-mm", "main=1.0,upper=1.5",
        "--sphere-radius-mm", "12.5", "--exclude", str(line),
    )
    got = tcpcal.calibrate(
        log, radius="nominal", ball_radius_mm={"main": 1.0, "upper": 1.5}, sphere_radius_mm=12.5, exclude=[line]
    )
    assert got.to_dict() == want
    assert want["excluded_lines"] == [line]
    want = cli.json("calibrate", name, "--json", "--method", "virtual-reference", "--sphere-fit", "geometric", "--robust")
    got = tcpcal.calibrate(log, method="virtual-reference", sphere_fit="geometric", robust=True)
    assert got.to_dict() == want


def test_reference_implementation_agrees(in_repo):
    expected = json.loads((DATA / "expected.json").read_text())
    for name in REFERENCE_LOGS:
        log = tcpcal.read_touch_log(rel(name))
        for method in ["virtual-reference", "joint"]:
            c = tcpcal.calibrate(log, method=method, radius="nominal")
            for stylus in c.styli:
                want = expected[name][method]["tcp_mm"][stylus]
                assert np.max(np.abs(c.tcp(stylus) - want)) < 1e-6, (name, method, stylus)


def test_arrays_out_have_the_documented_shapes_and_units(in_repo):
    log = tcpcal.read_touch_log(rel("three-styli-noisy-abc"))
    n = len(log)
    assert log.position_mm.shape == (n, 3) and log.rotation.shape == (n, 3, 3)
    np.testing.assert_allclose(log.position_m * 1000.0, log.position_mm, rtol=1e-15)
    assert log.line.dtype == np.uint64 and log.line.shape == (n,)
    assert len(log.stylus) == len(log.group) == n
    assert log.orientation("abc").shape == (n, 3) and log.orientation("quaternion").shape == (n, 4)
    assert log.joints_deg is None
    c = tcpcal.calibrate(log)
    k = len(c.styli)
    assert c.tcp_mm.shape == (k, 3) and c.std_mm.shape == (k, 3)
    assert c.covariance_mm2.shape == (k, 3, 3) and c.rms_residual_mm.shape == (k,)
    np.testing.assert_allclose(c.tcp_m * 1000.0, c.tcp_mm, rtol=1e-15)
    d = c.to_dict()
    for i, s in enumerate(d["styli"]):
        np.testing.assert_array_equal(c.covariance_mm2[i], s["covariance_mm2"])
        np.testing.assert_array_equal(c.std_mm[i], s["std_mm"])
        r = c.residuals(s["name"])
        np.testing.assert_array_equal(r["line"], [t["line"] for t in s["touches"]])
        assert r["group"] == [t["group"] for t in s["touches"]]
        np.testing.assert_array_equal(r["residual_mm"], [t["residual_mm"] for t in s["touches"]])
        assert c.consistency[i] == s["consistency"]
    assert c.warnings == d["warnings"]
    np.testing.assert_array_equal(c.sphere_center_mm, d["sphere_center_mm"])


@pytest.mark.parametrize("name", REFERENCE_LOGS)
def test_a_log_from_arrays_calibrates_as_its_file(in_repo, name):
    log = tcpcal.read_touch_log(rel(name))
    radii = {s: r for s, r in log.ball_radius_mm.items() if r is not None}
    want = tcpcal.calibrate(log)
    common = dict(sphere_radius_mm=log.sphere_radius_mm, ball_radius_mm=radii or None)
    from_matrices = tcpcal.TouchLog.from_arrays(
        log.stylus, log.group, position_mm=log.position_mm, rotation=log.rotation, **common
    )
    from_metres_quaternions = tcpcal.TouchLog.from_arrays(
        np.array(log.stylus), log.group, position_m=log.position_m,
        orientation=log.orientation("quaternion"), orientation_format="quaternion", **common,
    )
    for built in (from_matrices, from_metres_quaternions):
        assert len(built) == len(log) and built.styli == log.styli
        np.testing.assert_array_equal(built.line, np.arange(1, len(log) + 1))
        got = tcpcal.calibrate(built)
        assert np.max(np.abs(got.tcp_mm - want.tcp_mm)) < 1e-9


def test_from_arrays_takes_one_label_for_every_row_and_joints_in_either_unit():
    p = np.array([[0.0, 0.0, 500.0]] * 3)
    abc = np.array([[0.0, 0.0, 180.0], [10.0, 0.0, 180.0], [0.0, 10.0, 180.0]])
    q = np.array([[0.0, -90.0, 90.0, 0.0, 90.0, 0.0]] * 3)
    a = tcpcal.TouchLog.from_arrays("main", 1, position_mm=p, orientation=abc, joints_deg=q)
    b = tcpcal.TouchLog.from_arrays("main", [1, 1, 1], position_mm=p, orientation=abc, joints_rad=np.radians(q))
    assert a.group == ["1"] * 3 and a.stylus == ["main"] * 3
    np.testing.assert_allclose(a.joints_rad, b.joints_rad, rtol=1e-15)
    np.testing.assert_allclose(a.joints_deg, q, rtol=1e-14)
    np.testing.assert_allclose(a.orientation("abc"), abc, atol=1e-12)


def test_a_log_written_from_python_reads_back(tmp_path, in_repo):
    log = tcpcal.read_touch_log(rel("two-styli-noisy-quaternion"))
    path = tmp_path / "copy.csv"
    log.write(path)
    again = tcpcal.TouchLog.read(path)
    assert len(again) == len(log) and again.styli == log.styli
    np.testing.assert_allclose(tcpcal.calibrate(again).tcp_mm, tcpcal.calibrate(log).tcp_mm, rtol=0, atol=1e-9)
