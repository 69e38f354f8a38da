"""Robot: fk and ik as `tcpcal robot fk/ik --json` compute them."""

import numpy as np
import pytest

import tcpcal

Q_DEG = [10.0, -80.0, 70.0, -60.0, -90.0, 20.0]


def test_fk_matches_the_cli_in_both_units(cli):
    robot = tcpcal.Robot.load("ur10e")
    want = cli.json("robot", "fk", "ur10e", "--joints-deg=" + ",".join(map(str, Q_DEG)), "--json")
    p, r = robot.fk(joints_deg=Q_DEG)
    assert p.shape == (3,) and r.shape == (3, 3)
    np.testing.assert_allclose(p, want["position_mm"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(r, want["rotation"], rtol=0, atol=1e-12)
    p2, r2 = robot.fk(joints_rad=np.radians(Q_DEG))
    np.testing.assert_allclose(p2, p, atol=1e-9)
    many = np.array([Q_DEG, np.zeros(6), Q_DEG])
    pn, rn = robot.fk(joints_deg=many)
    assert pn.shape == (3, 3) and rn.shape == (3, 3, 3)
    np.testing.assert_array_equal(pn[0], p)
    np.testing.assert_array_equal(rn[2], r)


def test_ik_matches_the_cli_and_inverts_fk(cli):
    robot = tcpcal.Robot.load("ur10e")
    p, r = robot.fk(joints_deg=Q_DEG)
    solutions, solver = robot.ik(position_mm=p, rotation=r, seed_deg=Q_DEG)
    assert solver == "closed-form" and solutions.shape[1] == 6
    np.testing.assert_allclose(solutions[0], Q_DEG, atol=1e-6)
    for q in solutions:
        pq, rq = robot.fk(joints_deg=q)
        np.testing.assert_allclose(pq, p, atol=1e-6)
        np.testing.assert_allclose(rq, r, atol=1e-9)
    in_m, _ = robot.ik(position_m=p / 1000.0, rotation=r, seed_rad=np.radians(Q_DEG))
    np.testing.assert_allclose(in_m, solutions, atol=1e-9)
    abc = [0.0, 0.0, 180.0]
    pose = [600.0, -200.0, 400.0, *abc]
    want = cli.json("robot", "ik", "ur10e", "--pose-mm-deg=" + ",".join(map(str, pose)), "--json")
    got, solver = robot.ik(position_mm=pose[:3], abc_deg=abc)
    assert solver == want["solver"]
    np.testing.assert_allclose(got, want["solutions_deg"], atol=1e-9)


def test_robot_describes_itself():
    robot = tcpcal.Robot.load("ur10e")
    assert len(robot.joint_names) == 6
    limits = robot.joint_limits_deg
    assert limits.shape == (6, 2) and np.all(limits[:, 0] < limits[:, 1])
    with pytest.raises(tcpcal.UsageError):
        robot.fk(joints_deg=[1.0, 2.0])


def test_identify_needs_joints():
    from conftest import DATA

    log = tcpcal.read_touch_log(DATA / "one-stylus-exact-rotvec.csv")
    with pytest.raises(tcpcal.InputError):
        tcpcal.identify(log, tcpcal.Robot.load("ur10e"))


def test_identify_equals_the_cli_json(cli, tmp_path):
    from conftest import REPO

    path = tmp_path / "touches.csv"
    cli.run("simulate", REPO / "scenarios" / "studies" / "identification_stations.toml", "--export", path)
    want = cli.json("identify", path, "--robot", "ur10e", "--json")
    log = tcpcal.read_touch_log(path)
    assert log.joints_deg.shape == (len(log), 6)
    got = tcpcal.identify(log, tcpcal.Robot.load("ur10e"))
    assert got == want
    nominal = cli.json("identify", path, "--robot", "ur10e", "--json", "--radius", "nominal")
    assert tcpcal.identify(log, tcpcal.Robot.load("ur10e"), radius="nominal") == nominal
