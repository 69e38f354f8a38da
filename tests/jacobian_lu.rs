//! The hand-written 6×6 LU (`robot::JacobianLu`) against nalgebra's: the same solutions
//! bit for bit (so that studies keep their results), on random matrices, real Jacobians,
//! ties in the pivot search and singular matrices.

use proptest::prelude::*;
use std::path::Path;
use tcpcal::math::{Mat6, Vec6};
use tcpcal::robot::{ChainEnds, JacobianLu, Joints, load_urdf_file};

/// Asserts that both factorisations agree on invertibility and give bit-identical
/// solutions for `b`.
fn assert_same_as_nalgebra(m: &Mat6, b: &Vec6) {
    let ours = JacobianLu::new(m);
    let theirs = m.lu();
    assert_eq!(
        ours.is_invertible(),
        theirs.is_invertible(),
        "invertibility of {m}"
    );
    let (x, y) = (ours.solve(b), theirs.solve(b));
    assert_eq!(x.is_some(), y.is_some(), "solvability of {m}");
    if let (Some(x), Some(y)) = (x, y) {
        for i in 0..6 {
            assert_eq!(
                x[i].to_bits(),
                y[i].to_bits(),
                "x[{i}] of {m} \\ {b}: {x} vs {y}"
            );
        }
    }
}

fn matrix_strategy() -> impl Strategy<Value = Mat6> {
    prop::collection::vec(-10.0f64..10.0, 36).prop_map(|v| Mat6::from_column_slice(&v))
}

fn vector_strategy() -> impl Strategy<Value = Vec6> {
    prop::collection::vec(-1.0f64..1.0, 6).prop_map(|v| Vec6::from_column_slice(&v))
}

proptest! {
    #[test]
    fn random_matrices_solve_bit_for_bit_as_nalgebra(m in matrix_strategy(), b in vector_strategy()) {
        assert_same_as_nalgebra(&m, &b);
        // And the solution solves the system (the comparison alone could pass on garbage).
        let x = JacobianLu::new(&m).solve(&b).expect("a random matrix is invertible");
        let residual = (m * x - b).amax();
        prop_assert!(residual < 1e-6 * (1.0 + x.amax()), "residual {residual}");
    }

    #[test]
    fn ur10e_jacobians_solve_bit_for_bit_as_nalgebra(
        q in prop::collection::vec(-3.0f64..3.0, 6),
        b in vector_strategy(),
    ) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur10e.urdf");
        let chain = load_urdf_file(&path, &ChainEnds::default()).expect("UR10e loads").chain;
        let (_, jacobian) = chain.forward_with_jacobian(&Joints::from_column_slice(&q));
        assert_same_as_nalgebra(&jacobian, &b);
    }
}

#[test]
fn ties_in_the_pivot_search_and_singular_matrices_match_nalgebra() {
    let b = Vec6::new(0.3, -1.0, 2.0, 0.0, -0.0, 5.0);
    // Equal magnitudes with opposite signs: the first one is the pivot.
    let mut ties = Mat6::identity();
    ties[(2, 0)] = -1.0;
    ties[(4, 0)] = 1.0;
    ties[(3, 1)] = -1.0;
    assert_same_as_nalgebra(&ties, &b);
    // A zero column (skipped, not invertible) and a repeated row.
    let mut zero_column = Mat6::from_fn(|r, c| (r * 7 + c * 3) as f64 % 5.0 - 2.0);
    zero_column.set_column(2, &Vec6::zeros());
    assert_same_as_nalgebra(&zero_column, &b);
    assert!(!JacobianLu::new(&zero_column).is_invertible());
    let mut repeated = Mat6::from_fn(|r, c| ((r + 1) * (c + 2)) as f64 + (r as f64).sin());
    let row = repeated.row(1).into_owned();
    repeated.set_row(4, &row);
    assert_same_as_nalgebra(&repeated, &b);
    assert_same_as_nalgebra(&Mat6::zeros(), &b);
    // The UR10e at its wrist singularity (joint 5 at zero).
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur10e.urdf");
    let chain = load_urdf_file(&path, &ChainEnds::default())
        .expect("UR10e loads")
        .chain;
    let (_, jacobian) = chain.forward_with_jacobian(&Joints::new(0.1, -1.2, 1.4, -0.3, 0.0, 0.7));
    assert_same_as_nalgebra(&jacobian, &b);
    // Permutations: every row order of a fixed well-conditioned matrix.
    let base =
        Mat6::from_fn(|r, c| 1.0 / (1.0 + r as f64 + 2.0 * c as f64) + (r == c) as u8 as f64);
    for shift in 0..6 {
        let permuted = Mat6::from_fn(|r, c| base[((r + shift) % 6, c)]);
        assert_same_as_nalgebra(&permuted, &b);
    }
}
