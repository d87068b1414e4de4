use aero_model::*;
fn main() {
    let ac = research_airliner();
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (v, h) = (
        args.first().copied().unwrap_or(68.0),
        args.get(1).copied().unwrap_or(1000.0),
    );
    let t = trim(
        &ac,
        TrimCondition {
            airspeed_mps: v,
            altitude_m: h,
            flight_path_rad: 0.0,
        },
    )
    .unwrap();
    println!(
        "trim alpha {:.3} deg de {:.3} deg T {:.0} N nz {:.4}",
        t.state.alpha_rad.to_degrees(),
        t.elevator_rad.to_degrees(),
        t.thrust_n,
        t.nz_g()
    );
    let l = linearise(&t).unwrap();
    for (n, val) in l.derivatives().named() {
        print!("{n}={val:.4} ");
    }
    println!();
    let m = modes(&l.a).unwrap();
    println!("sp {:?}\nph {:?}", m.short_period, m.phugoid);
}
