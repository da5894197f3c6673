use epas_tuner::evaluation::*;
use epas_tuner::setup::load::*;
fn main() {
    let base = default_setup().unwrap();
    let opts = EvalOptions {
        only_groups: Some(QUICK_GROUPS.iter().map(|s| s.to_string()).collect()),
        ..Default::default()
    };
    let get = |e: &Evaluation, id: &str| {
        e.metrics
            .iter()
            .find(|m| m.id == id)
            .and_then(|m| m.value)
            .unwrap_or(f64::NAN)
    };
    let mut args = std::env::args().skip(1);
    let damp: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(1.0);
    let tstar: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(0.5);
    let fc: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(250.0);
    println!("damping gain {damp}");
    println!("    A      B  |   T9 deadband  T10 buildup   T1 friction   T7   R3");
    for a in [0.1, 0.2, 0.2864, 0.4] {
        for b in [0.25, 0.3, 0.3421, 0.4] {
            let mut s = set_param(&base, "ecu.bst.curves[5].a", a).unwrap();
            s = set_param(&s, "ecu.bst.curves[5].b", b).unwrap();
            s = set_param(&s, "ecu.active_damping.gain", damp).unwrap();
            s.metric_options.deadband_torque_nm = tstar;
            s.steering.friction.coulomb_n = fc;
            s.steering.friction.static_n = fc * 1.04;
            match evaluate(&s, &opts, &|_| {}) {
                Ok(e) => println!(
                    "{a:6.3} {b:6.3} | {:10.3} {:10.4} {:10.3} {:8.3} {:6.3}",
                    get(&e, "T9"),
                    get(&e, "T10"),
                    get(&e, "T1"),
                    get(&e, "T7"),
                    get(&e, "R3")
                ),
                Err(er) => println!("{a} {b}: {er}"),
            }
        }
    }
}
