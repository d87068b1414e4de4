//! The matrix exponential on closed forms (moved from the unit tests).

use aero_model::expm;

#[test]
fn exp_of_diagonal_and_nilpotent() {
    let mut m = [[0.0; 5]; 5];
    m[0][0] = -2.0;
    m[1][1] = 0.5;
    m[2][3] = 3.0; // nilpotent block: exp = I + N
    let e = expm(&m);
    assert!((e[0][0] - (-2.0f64).exp()).abs() < 1e-14);
    assert!((e[1][1] - 0.5f64.exp()).abs() < 1e-14);
    assert!((e[2][3] - 3.0).abs() < 1e-13);
    assert!((e[4][4] - 1.0).abs() < 1e-15);
}

#[test]
fn rotation_block() {
    let mut m = [[0.0; 5]; 5];
    let w = 7.3;
    m[0][1] = w;
    m[1][0] = -w;
    let e = expm(&m);
    assert!((e[0][0] - w.cos()).abs() < 1e-12);
    assert!((e[0][1] - w.sin()).abs() < 1e-12);
}
