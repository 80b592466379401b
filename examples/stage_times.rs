//! Per-stage wall time of the `analyze` document, part by part, for throughput work.
//!
//! Runs the stages of [`sensorless::analysis::analyze_with`] one by one with its default options
//! (200 Monte Carlo draws, default plan budgets) and prints one tab-separated line per part, then
//! the total, mean and median of each stage and its share of the total.
//!
//! Usage: `cargo run --release --example stage_times -- DIR...`. Monte Carlo draws run on rayon's
//! global pool (`RAYON_NUM_THREADS`, default 1 here so that the stages are timed on one core).
//!
//! `--budget SECONDS` sets the plan search's time budget (default 10 s, as `analyze`), to compare
//! the other stages of two builds quickly; `--work N` sets its work budget (state transitions);
//! `--skip-plan` leaves out the plan, margin and Monte Carlo stages altogether (their columns read
//! 0). With `--dump SECONDS` it instead prints each part's whole `analyze` document (one JSON line,
//! plan search budget SECONDS), to compare the results of two builds; `--dump-mechanics` prints
//! only the `lemma` and `theorem` objects of that document (the stages timed here), which is
//! quicker.

use std::path::PathBuf;
use std::time::Instant;

use sensorless::analysis::{analyze_with, AnalyzeOptions, Mechanics, ANALYZE_MONTE_CARLO_DRAWS};
use sensorless::batch::discover;
use sensorless::margin::{plan_margin, MarginOptions};
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{shortest_plan, PlanOptions, PlanStatus};
use sensorless::planar::PoseMechanics;
use sensorless::pose::gauss_map_probabilities;
use sensorless::pose::solid_angle_probabilities;
use sensorless::pose::Stability;
use sensorless::tip::tip_edges;

/// The allocator the `sensorless` binary uses (see `src/main.rs`), so that the stages are timed
/// as the tool runs them.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

const STAGES: [&str; 9] = [
    "load+hull",
    "landscape",
    "probabilities",
    "push+squeeze",
    "lemma",
    "theorem",
    "plan",
    "margin_lp",
    "monte_carlo",
];

/// Removes `name VALUE` from `args` and parses VALUE (the tool's own flags; no CLI crate for an
/// example).
fn take_value<T: std::str::FromStr>(args: &mut Vec<String>, name: &str) -> Option<T> {
    let i = args.iter().position(|a| a == name)?;
    let value = args
        .get(i + 1)
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{name} needs a value"));
    args.drain(i..i + 2);
    Some(value)
}

/// Removes the switch `name` from `args`; whether it was there.
fn take_switch(args: &mut Vec<String>, name: &str) -> bool {
    args.iter()
        .position(|a| a == name)
        .map(|i| args.remove(i))
        .is_some()
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build_global();
    }
    let dump: Option<f64> = take_value(&mut args, "--dump");
    let dump_mechanics = take_switch(&mut args, "--dump-mechanics");
    let budget: Option<f64> = take_value(&mut args, "--budget");
    let work: Option<u64> = take_value(&mut args, "--work");
    let skip_plan = take_switch(&mut args, "--skip-plan");
    let plan_options = PlanOptions {
        budget_seconds: budget.unwrap_or(PlanOptions::default().budget_seconds),
        budget_work: work,
        ..PlanOptions::default()
    };
    let dirs: Vec<PathBuf> = args.iter().map(PathBuf::from).collect();
    let parts = discover(&dirs).expect("inputs readable");
    if let Some(seconds) = dump {
        let options = AnalyzeOptions {
            plan: PlanOptions::default().budget_seconds(seconds),
            ..AnalyzeOptions::default()
        };
        for path in &parts {
            if let Ok(part) = Part::load(path, &PartOptions::default()) {
                let a = analyze_with(&part, &options);
                println!("{}", serde_json::to_string(&a).expect("serialisable"));
            }
        }
        return;
    }
    if dump_mechanics {
        let device = AnalyzeOptions::default().plan.device;
        for path in &parts {
            if let Ok(part) = Part::load(path, &PartOptions::default()) {
                let land = part.landscape();
                let (lemma, theorem) = match Mechanics::new(&land) {
                    Ok(m) => {
                        let t = m.theorem(&land, &device);
                        (Some(m.lemma), Some(t))
                    }
                    Err(_) => (None, None),
                };
                let doc = serde_json::json!({
                    "part": path.display().to_string(),
                    "lemma": lemma,
                    "theorem": theorem,
                });
                println!("{doc}");
            }
        }
        return;
    }
    let mut all: Vec<[f64; 9]> = Vec::new();
    println!("part\tfaces\t{}\tplan_status", STAGES.join("\t"));
    for path in &parts {
        let mut t = [0.0; 9];
        let mut clock = Instant::now();
        let mut lap = |t: &mut [f64; 9], i: usize| {
            t[i] = clock.elapsed().as_secs_f64();
            clock = Instant::now();
        };
        let Ok(part) = Part::load(path, &PartOptions::default()) else {
            continue;
        };
        lap(&mut t, 0);
        let land = part.landscape();
        lap(&mut t, 1);
        let _ = solid_angle_probabilities(&land);
        let _ = gauss_map_probabilities(&land);
        lap(&mut t, 2);
        for rf in land
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable)
        {
            let _ = PoseMechanics::new(rf, &part.tolerances);
            let _ = tip_edges(&land, rf.face, &PlanOptions::default().device);
        }
        lap(&mut t, 3);
        let mech = Mechanics::new(&land).ok();
        lap(&mut t, 4);
        let _theorem = mech
            .as_ref()
            .map(|m| m.theorem(&land, &PlanOptions::default().device));
        lap(&mut t, 5);
        let plan = (!skip_plan)
            .then(|| shortest_plan(&land, &plan_options).ok())
            .flatten();
        lap(&mut t, 6);
        let status = plan.as_ref().map(|p| p.status);
        if let Some(p) = plan.as_ref().filter(|p| p.status == PlanStatus::Found) {
            let m = MarginOptions::default();
            let _ = plan_margin(&land, &p.steps, &m.clone().draws(0));
            lap(&mut t, 7);
            let _ = plan_margin(&land, &p.steps, &m.draws(ANALYZE_MONTE_CARLO_DRAWS));
            lap(&mut t, 8);
            // The second call repeats the LP: Monte Carlo is the difference.
            t[8] = (t[8] - t[7]).max(0.0);
        }
        println!(
            "{}\t{}\t{}\t{:?}",
            path.display(),
            part.hull.faces.len(),
            t.iter()
                .map(|x| format!("{x:.4}"))
                .collect::<Vec<_>>()
                .join("\t"),
            status
        );
        all.push(t);
    }
    let total: f64 = all.iter().flatten().sum();
    println!("\nstage\ttotal_s\tmean_s\tmedian_s\tmax_s\tshare");
    for (i, name) in STAGES.iter().enumerate() {
        let mut v: Vec<f64> = all.iter().map(|t| t[i]).collect();
        v.sort_by(f64::total_cmp);
        let sum: f64 = v.iter().sum();
        let n = v.len().max(1);
        println!(
            "{name}\t{sum:.3}\t{:.4}\t{:.4}\t{:.3}\t{:.1} %",
            sum / n as f64,
            v.get(n / 2).copied().unwrap_or(0.0),
            v.last().copied().unwrap_or(0.0),
            100.0 * sum / total.max(f64::MIN_POSITIVE)
        );
    }
    println!("all\t{total:.3}\tparts {}", all.len());
}
