//! The fast functions of the derivative evaluation against libm (aero_model::fastmath).

use aero_model::atmosphere::{self, TROPOPAUSE_M};
use aero_model::fastmath::{self, SIN_COS_DOMAIN_RAD};
use aero_model::{research_airliner, Airframe, State, ThrustSetting};
use rand::{RngExt, SeedableRng};

/// Distance in units in the last place (both finite, same sign or one of them zero).
fn ulps(a: f64, b: f64) -> u64 {
    assert!(a.is_finite() && b.is_finite(), "{a} {b}");
    if a == b {
        return 0;
    }
    assert!(
        a.signum() == b.signum(),
        "sign differs: {a:e} against {b:e}"
    );
    let (ia, ib) = (a.abs().to_bits() as i64, b.abs().to_bits() as i64);
    (ia - ib).unsigned_abs()
}

/// The research airliner at 40 kN of thrust at 68 m/s, its thrust law's exponent `n`.
fn airframe_with_thrust_exponent(n: f64) -> Airframe {
    let mut ac = research_airliner();
    ac.propulsion.thrust_speed_exponent = n;
    Airframe::new(
        ac,
        ThrustSetting {
            thrust_trim_n: 40_000.0,
            airspeed_trim_mps: 68.0,
        },
    )
}

fn rng() -> rand::rngs::Xoshiro256PlusPlus {
    rand::rngs::Xoshiro256PlusPlus::seed_from_u64(19)
}

#[test]
fn sin_cos_is_within_one_ulp_of_libm_and_falls_back_outside() {
    let d = SIN_COS_DOMAIN_RAD;
    let mut points: Vec<f64> = (0..=200_000)
        .map(|i| -d + 2.0 * d * i as f64 / 200_000.0)
        .collect();
    let mut r = rng();
    points.extend((0..200_000).map(|_| r.random_range(-d..=d)));
    // tiny, zero, signed zero and the ends of the domain
    points.extend([
        0.0,
        -0.0,
        1e-300,
        -1e-300,
        1e-9,
        -1e-9,
        1e-4,
        d,
        -d,
        f64::from_bits(d.to_bits() - 1),
    ]);
    let (mut max_sin, mut max_cos, mut differ) = (0, 0, 0usize);
    for &x in &points {
        let (s, c) = fastmath::sin_cos(x);
        let (sl, cl) = x.sin_cos();
        max_sin = max_sin.max(ulps(s, sl));
        max_cos = max_cos.max(ulps(c, cl));
        differ += usize::from(s != sl || c != cl);
    }
    assert!(max_sin <= 1, "sin: {max_sin} ulp");
    assert!(max_cos <= 1, "cos: {max_cos} ulp");
    // zero keeps its sign, as libm's
    assert_eq!(fastmath::sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
    println!(
        "sin_cos on |x| <= pi/4: {} points, max {max_sin} ulp (sin) {max_cos} ulp (cos), {differ} differ from libm",
        points.len()
    );
    // outside the domain: libm itself, bit for bit
    let mut outside: Vec<f64> = (1..=100_000)
        .map(|i| d + 10.0 * i as f64 / 100_000.0)
        .flat_map(|x| [x, -x])
        .collect();
    outside.extend([f64::from_bits(d.to_bits() + 1), 1.0, -1.0, 1e6, -1e300]);
    for &x in &outside {
        let (s, c) = fastmath::sin_cos(x);
        let (sl, cl) = x.sin_cos();
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (sl.to_bits(), cl.to_bits()),
            "{x}"
        );
    }
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (s, c) = fastmath::sin_cos(x);
        assert!(s.is_nan() && c.is_nan(), "{x}");
    }
}

#[test]
fn density_is_within_ten_ulp_of_libm_and_falls_back_outside() {
    let mut points: Vec<f64> = (0..=220_000)
        .map(|i| TROPOPAUSE_M * i as f64 / 220_000.0)
        .collect();
    let mut r = rng();
    points.extend((0..100_000).map(|_| r.random_range(0.0..=TROPOPAUSE_M)));
    // the nodes, the midpoints between them (the largest |u|) and either side of each
    for k in 0..=22 {
        for h in [500.0 * k as f64, 500.0 * k as f64 + 250.0] {
            if (0.0..=TROPOPAUSE_M).contains(&h) {
                points.extend([h, f64::from_bits(h.to_bits() + 1)]);
                if h > 0.0 {
                    points.push(f64::from_bits(h.to_bits() - 1));
                }
            }
        }
    }
    let (mut max, mut differ) = (0, 0usize);
    for &h in &points {
        let (f, l) = (fastmath::density(h), atmosphere::density(h));
        max = max.max(ulps(f, l));
        differ += usize::from(f != l);
    }
    assert!(max <= 10, "density: {max} ulp");
    println!(
        "density on 0..11 km: {} points, max {max} ulp, {differ} differ from libm",
        points.len()
    );
    // outside: the libm form, bit for bit (below sea level, the stratosphere, NaN)
    let mut outside: Vec<f64> = (1..=10_000).map(|i| -500.0 * i as f64 / 10_000.0).collect();
    outside.extend((1..=10_000).map(|i| TROPOPAUSE_M + 9000.0 * i as f64 / 10_000.0));
    outside.extend([
        -1e-300,
        f64::from_bits(TROPOPAUSE_M.to_bits() + 1),
        20_000.0,
    ]);
    for &h in &outside {
        assert_eq!(
            fastmath::density(h).to_bits(),
            atmosphere::density(h).to_bits(),
            "{h}"
        );
    }
    assert!(fastmath::density(f64::NAN).is_nan());
}

/// The evaluation with the fast functions stays within a few ulp of the libm one, state by
/// state, over the envelope the simulations fly (`evaluate` against `evaluate_libm`).
#[test]
fn fast_evaluation_agrees_with_the_libm_one() {
    let af = airframe_with_thrust_exponent(research_airliner().propulsion.thrust_speed_exponent);
    let mut r = rng();
    let mut worst = 0.0f64;
    for _ in 0..20_000 {
        let x = State {
            airspeed_mps: r.random_range(40.0..120.0),
            alpha_rad: r.random_range(-0.3..0.6),
            q_rad_s: r.random_range(-0.5..0.5),
            theta_rad: r.random_range(-0.5..0.8),
            altitude_m: r.random_range(0.0..10_000.0),
        };
        let de = r.random_range(-0.3..0.3);
        let fast = af.evaluate(&x, de);
        let exact = af.evaluate_libm(&x, de);
        let pairs = fast.xdot.iter().zip(exact.xdot.iter()).chain([
            (&fast.ax_mps2, &exact.ax_mps2),
            (&fast.az_mps2, &exact.az_mps2),
            (&fast.axk_mps2, &exact.axk_mps2),
            (&fast.qbar_pa, &exact.qbar_pa),
        ]);
        // relative to the size of the terms that are summed (accelerations of order g)
        for (a, b) in pairs {
            let scale = b.abs().max(1.0);
            worst = worst.max((a - b).abs() / scale);
        }
        assert!((fast.thrust_n - exact.thrust_n).abs() <= 1e-15 * exact.thrust_n);
        // the RK4 stages' derivative is the evaluation's
        assert_eq!(af.derivative(&x, de), fast.xdot);
    }
    assert!(worst < 1e-13, "worst relative difference {worst:e}");
}

/// The thrust law's classified exponent gives powi's and powf's bits.
#[test]
fn thrust_law_is_powi_or_powf_bit_for_bit() {
    let mut r = rng();
    for n in [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 0.5, -0.7, 2.5] {
        let af = airframe_with_thrust_exponent(n);
        for _ in 0..2000 {
            let v: f64 = r.random_range(1.0..200.0);
            let ratio = (v / 68.0f64).max(1e-6);
            let f = if n == f64::trunc(n) {
                ratio.powi(n as i32)
            } else {
                ratio.powf(n)
            };
            assert_eq!(
                af.thrust_n(v).to_bits(),
                (40_000.0 * f).to_bits(),
                "n {n} v {v}"
            );
        }
    }
}

#[test]
fn first_non_finite_agrees_with_a_scalar_scan_at_every_position_and_kind() {
    use aero_model::fastmath::first_non_finite;
    let scalar = |v: &[f64]| v.iter().position(|x| !x.is_finite());
    for n in [0usize, 1, 7, 8, 63, 64, 65, 129, 1000] {
        let base: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 1e300).collect();
        assert_eq!(first_non_finite(&base), None, "n = {n}");
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..n {
                let mut v = base.clone();
                v[k] = bad;
                // a second bad value later must not be the one reported
                if k + 3 < n {
                    v[k + 3] = f64::NAN;
                }
                assert_eq!(first_non_finite(&v), scalar(&v), "n = {n}, k = {k}, {bad}");
                assert_eq!(first_non_finite(&v), Some(k));
            }
        }
    }
    // the largest finite values: x * 0 stays zero (no overflow to infinity)
    assert_eq!(
        first_non_finite(&[f64::MAX, -f64::MAX, f64::MIN_POSITIVE]),
        None
    );
}

/// Bits of every field of an evaluation (so that NaN compares equal to NaN).
fn evaluation_bits(e: &aero_model::Evaluation) -> Vec<u64> {
    e.xdot
        .iter()
        .chain([&e.ax_mps2, &e.az_mps2, &e.axk_mps2, &e.thrust_n, &e.qbar_pa])
        .map(|v| v.to_bits())
        .collect()
}

/// A batch's lanes are bit for bit the one-state evaluation, RK4 step and fast functions of
/// each lane's state: states inside the fast functions' domains, lanes outside them (angles
/// past 45 deg, altitudes below sea level and in the stratosphere, tiny angles, NaN) mixed
/// with lanes inside, for two, three and four lanes and thrust laws of every exponent class.
#[test]
fn lanes_are_bit_for_bit_the_one_state_evaluation() {
    fn check<const L: usize>(af: &Airframe, r: &mut rand::rngs::Xoshiro256PlusPlus) {
        let draw = |r: &mut rand::rngs::Xoshiro256PlusPlus| -> (State, f64) {
            let mut x = State {
                airspeed_mps: r.random_range(40.0..120.0),
                alpha_rad: r.random_range(-0.3..0.6),
                q_rad_s: r.random_range(-0.5..0.5),
                theta_rad: r.random_range(-0.5..0.8),
                altitude_m: r.random_range(0.0..10_000.0),
            };
            match r.random_range(0..12) {
                0 => x.alpha_rad = r.random_range(0.8..1.5),
                1 => x.theta_rad = r.random_range(-2.0..-1.0),
                2 => x.altitude_m = r.random_range(-500.0..0.0),
                3 => x.altitude_m = r.random_range(11_000.0..15_000.0),
                4 => x.alpha_rad = 1e-10,
                5 => x.altitude_m = f64::NAN,
                6 => x.alpha_rad = f64::NAN,
                _ => {}
            }
            (x, r.random_range(-0.3..0.3))
        };
        for _ in 0..3000 {
            let lanes: [(State, f64); L] = std::array::from_fn(|_| draw(r));
            let x = [0, 1, 2, 3, 4].map(|i| lanes.map(|(s, _)| s.to_array()[i]));
            let de = lanes.map(|(_, d)| d);
            let e = af.evaluate_lanes(&x, &de);
            let d = af.derivative_lanes(&x, &de);
            let step = af.rk4_step_from_lanes(&x, &de, 0.01, &e.xdot);
            for (l, (s, de)) in lanes.iter().enumerate() {
                let one = af.evaluate(s, *de);
                assert_eq!(
                    evaluation_bits(&e.lane(l)),
                    evaluation_bits(&one),
                    "lane {l} of {s:?}"
                );
                let dl: Vec<u64> = d.iter().map(|v| v[l].to_bits()).collect();
                let d1: Vec<u64> = af.derivative(s, *de).iter().map(|v| v.to_bits()).collect();
                assert_eq!(dl, d1);
                let sl: Vec<u64> = step.iter().map(|v| v[l].to_bits()).collect();
                let s1: Vec<u64> = af
                    .rk4_step_from(s, *de, 0.01, &one.xdot)
                    .to_array()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect();
                assert_eq!(sl, s1, "step of lane {l} of {s:?}");
            }
            let (sn, cs) = fastmath::sin_cos_lanes(x[1]);
            let rho = fastmath::density_lanes(x[4]);
            for l in 0..L {
                let (s1, c1) = fastmath::sin_cos(x[1][l]);
                assert_eq!(
                    (sn[l].to_bits(), cs[l].to_bits()),
                    (s1.to_bits(), c1.to_bits())
                );
                assert_eq!(rho[l].to_bits(), fastmath::density(x[4][l]).to_bits());
            }
        }
    }
    let mut r = rng();
    for exponent in [0.0, 1.0, 2.0, -1.0, 3.0, -0.7] {
        let af = airframe_with_thrust_exponent(exponent);
        check::<2>(&af, &mut r);
        check::<3>(&af, &mut r);
        check::<4>(&af, &mut r);
    }
}
