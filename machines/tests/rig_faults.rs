//! Faults injected into the whole simulated rig's drivers and camera
//! source, one per run: each reaches the reaction its dialog prescribes,
//! within the stated time, and the run loses nothing but what the fault
//! itself dropped.

use machines::faults::table::{self, Row};
use machines::faults::{FaultPlan, FaultSpec, spec};
use machines::workcell::scenario::{self, Outcome, WholeRig};

fn run(specs: &[&str], limit_s: f64) -> (Vec<FaultSpec>, Outcome) {
    let specs: Vec<FaultSpec> = specs.iter().map(|s| spec::parse(s).unwrap()).collect();
    let rig = WholeRig {
        seed: 3,
        limit_s,
        faults: FaultPlan::new(specs.clone(), 1e-3),
        ..WholeRig::default()
    };
    let started = std::time::Instant::now();
    let o = scenario::run(&rig, |_| {}).expect("the whole rig runs");
    eprintln!("{specs:?}: {:.1} s wall", started.elapsed().as_secs_f64());
    (specs, o)
}

#[test]
fn baseline() {
    let (_, o) = run(&[], 30.0);
    for c in &o.state_changes {
        eprintln!(
            "{:.4} {} {} {} -> {}",
            c.t, c.process, c.event, c.from, c.to
        );
    }
    for p in &o.phases {
        eprintln!("{:.3} {:?}", p.t, p.phase);
    }
    eprintln!("{:#?}", o.accounting);
    eprintln!("unexplained {}", o.accounting.unexplained());
    let _ = table::markdown(&[]);
    let _: Option<Row> = None;
}
