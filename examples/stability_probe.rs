//! The plan verdict of one part and its verdict stability on perturbed copies (diagnostic).
//!
//! Usage: `cargo run --release --example stability_probe -- PART [COPIES]` (default
//! [`sensorless::stability::DEFAULT_COPIES`]). Prints the nominal verdict on one line, then the
//! `stability` object of the `analyze` document (docs/schema.md) with every disagreeing copy's
//! perturbation and reason.

use std::path::PathBuf;

use sensorless::deadline::Deadline;
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{shortest_plan, PlanOptions};
use sensorless::stability::{verdict_stability, DEFAULT_COPIES};

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next().map(PathBuf::from) else {
        eprintln!("usage: stability_probe PART [COPIES]");
        std::process::exit(2);
    };
    let copies = args
        .next()
        .map(|c| c.parse().expect("COPIES is a count"))
        .unwrap_or(DEFAULT_COPIES);
    let part = match Part::load(&path, &PartOptions::default()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("rejected: {e}");
            std::process::exit(1);
        }
    };
    let land = part.landscape();
    let options = PlanOptions::default();
    let r = shortest_plan(&land, &options).expect("the planner models the part");
    println!(
        "nominal {:?} {:?} order {} stable faces {} length {:?} reason {:?}",
        r.status, r.goal, r.symmetry_order, r.stable_faces, r.length, r.reason
    );
    let s = verdict_stability(&part, &r, &options, copies, &Deadline::none()).expect("no deadline");
    println!(
        "{}",
        serde_json::to_string_pretty(&s).expect("serialisable")
    );
}
