//! The elevator actuator: first-order lag, rate and position limits (moved from the unit
//! tests).

use aero_model::ActuatorData;
use fcs_law::Actuator;

fn data() -> ActuatorData {
    ActuatorData {
        time_constant_s: 0.1,
        rate_limit_rad_s: 1.0,
        position_limit_rad: 0.5,
    }
}

#[test]
fn small_step_follows_first_order_lag() {
    let dt = 0.01;
    let mut a = Actuator::new(data(), 0.0, dt);
    let cmd = 0.001; // far below the rate limit
    let mut p = 0.0;
    for _ in 0..10 {
        p = a.step(cmd);
    }
    // after one time constant: 1 - e^-1
    assert!((p / cmd - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    assert_eq!(a.rate_limited_steps, 0);
}

#[test]
fn rate_and_position_limits_hold() {
    let dt = 0.01;
    let mut a = Actuator::new(data(), 0.0, dt);
    let mut last = 0.0;
    for _ in 0..200 {
        let p = a.step(10.0);
        assert!((p - last) <= 1.0 * dt + 1e-15);
        assert!(p <= 0.5);
        last = p;
    }
    assert!(a.rate_limited_steps > 0);
    assert!(a.position_limited_steps > 0);
    assert_eq!(last, 0.5);
}
