//! Rotation conventions: KUKA A,B,C, roll-pitch-yaw, quaternions, rotation vectors.

use proptest::prelude::*;
use tcpcal::math::*;

fn close(a: &Mat3, b: &Mat3) -> f64 {
    (a - b).norm()
}

#[test]
fn abc_is_rz_ry_rx() {
    let r = abc_to_matrix(deg(30.0), deg(-20.0), deg(110.0));
    let expected = rot_z(deg(30.0)) * rot_y(deg(-20.0)) * rot_x(deg(110.0));
    assert!(close(&r, &expected) < 1e-15);
}

#[test]
fn abc_round_trip_at_gimbal_lock() {
    for b in [90.0, -90.0] {
        for (a, c) in [(0.0, 0.0), (30.0, 10.0), (-170.0, 45.0), (180.0, -180.0)] {
            let r = abc_to_matrix(deg(a), deg(b), deg(c));
            let (a2, b2, c2) = matrix_to_abc(&r);
            assert!((b2 - deg(b)).abs() < 1e-7, "B {b}: got {}", b2.to_degrees());
            assert!(
                close(&abc_to_matrix(a2, b2, c2), &r) < 1e-9,
                "A {a} B {b} C {c}"
            );
        }
    }
}

#[test]
fn abc_round_trip_at_180() {
    // The paper's groups 1 and 3: C = −180° and C = 180° are one rotation.
    let r1 = abc_to_matrix(deg(-180.0), 0.0, deg(-180.0));
    let r3 = abc_to_matrix(deg(-180.0), 0.0, deg(180.0));
    assert!(close(&r1, &r3) < 1e-15);
    for (a, b, c) in [(180.0, 0.0, 180.0), (-180.0, 0.0, 90.0), (0.0, 0.0, -180.0)] {
        let r = abc_to_matrix(deg(a), deg(b), deg(c));
        let (a2, b2, c2) = matrix_to_abc(&r);
        assert!(close(&abc_to_matrix(a2, b2, c2), &r) < 1e-14);
    }
}

#[test]
fn rotation_vector_at_pi() {
    for axis in [
        Vec3::x(),
        Vec3::y(),
        Vec3::z(),
        Vec3::new(1.0, 1.0, 0.0).normalize(),
    ] {
        let v = axis * std::f64::consts::PI;
        let r = rotvec_to_matrix(&v);
        let v2 = matrix_to_rotvec(&r);
        assert!(close(&rotvec_to_matrix(&v2), &r) < 1e-12);
        assert!((v2.norm() - std::f64::consts::PI).abs() < 1e-9);
    }
}

#[test]
fn quaternion_rejects_non_unit() {
    assert!(quaternion_to_matrix(0.5, 0.0, 0.0, 0.0).is_none());
    assert!(quaternion_to_matrix(f64::NAN, 0.0, 0.0, 0.0).is_none());
    assert!(quaternion_to_matrix(1.0, 0.0, 0.0, 0.0).is_some());
}

proptest! {
    #[test]
    fn abc_round_trip(a in -180.0f64..180.0, b in -90.0f64..90.0, c in -180.0f64..180.0) {
        let r = abc_to_matrix(deg(a), deg(b), deg(c));
        let (a2, b2, c2) = matrix_to_abc(&r);
        prop_assert!(close(&abc_to_matrix(a2, b2, c2), &r) < 1e-9);
        prop_assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rpy_is_abc_reversed(roll in -180.0f64..180.0, pitch in -90.0f64..90.0, yaw in -180.0f64..180.0) {
        let r = rpy_to_matrix(deg(roll), deg(pitch), deg(yaw));
        prop_assert!(close(&r, &(rot_z(deg(yaw)) * rot_y(deg(pitch)) * rot_x(deg(roll)))) < 1e-14);
        let (r2, p2, y2) = matrix_to_rpy(&r);
        prop_assert!(close(&rpy_to_matrix(r2, p2, y2), &r) < 1e-9);
    }

    #[test]
    fn quaternion_and_rotvec_round_trip(a in -180.0f64..180.0, b in -90.0f64..90.0, c in -180.0f64..180.0) {
        let r = abc_to_matrix(deg(a), deg(b), deg(c));
        let (w, x, y, z) = matrix_to_quaternion(&r);
        prop_assert!(w >= 0.0);
        let rq = quaternion_to_matrix(w, x, y, z).expect("unit");
        prop_assert!(close(&rq, &r) < 1e-12);
        let v = matrix_to_rotvec(&r);
        prop_assert!(close(&rotvec_to_matrix(&v), &r) < 1e-12);
    }
}
