//! `sensorless graph`: the Stable-state Transference Graph G_S(α_T) as text, DOT or JSON.

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::{bail, Result};

use sensorless::analysis::{ErrorDocument, Mechanics, ToleranceInfo, SCHEMA_VERSION};
use sensorless::part::Part;
use sensorless::tip::Tilts;
use sensorless::transfer::{sweep, TransferGraph};

use super::args::GraphArgs;

/// The `graph --json` document: the graph, with the schema version and the tolerances it was
/// computed at.
#[derive(serde::Serialize)]
struct GraphOutput<'a, G: serde::Serialize> {
    schema_version: u32,
    #[serde(flatten)]
    graph: &'a G,
    tolerances: ToleranceInfo,
}

pub fn run(g: &GraphArgs) -> Result<ExitCode> {
    let options = g.part.options()?;
    let part = match Part::load(&g.part.path, &options) {
        Ok(p) => p,
        Err(e) => {
            if g.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&ErrorDocument::new(&g.part.path, &e))?
                );
            }
            eprintln!("rejected: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    let land = part.landscape();
    let mech = match Mechanics::new(&land) {
        Ok(m) => m,
        Err(e) => bail!(
            "{}: push functions not available: {e}",
            g.part.path.display()
        ),
    };
    let faces = mech.faces_after();
    let device = g.device.device()?;
    let tilts = Tilts::new(&land, &device);
    let graphs = sweep(&land, &faces, &tilts);
    // α_T: as asked, else the Theorem's choice, else the interval containing 0.
    let wanted = match g.alpha_t {
        Some(a) => a.rem_euclid(std::f64::consts::TAU),
        None => mech.theorem_with(&land, &tilts).alpha_t.unwrap_or(0.0),
    };
    let tau = std::f64::consts::TAU;
    let Some(graph) = graphs.iter().find(|gr| {
        let [lo, hi] = gr.interval;
        (lo..hi).contains(&wanted) || (lo..hi).contains(&(wanted + tau))
    }) else {
        bail!(
            "α_T = {wanted} lies on a critical value of the sweep: the graph is not defined there"
        );
    };
    if g.json {
        let out = GraphOutput {
            schema_version: SCHEMA_VERSION,
            graph,
            tolerances: ToleranceInfo::of(&part, &device),
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else if g.dot {
        print!("{}", dot(graph));
    } else {
        print!("{}", text(graph));
    }
    Ok(ExitCode::SUCCESS)
}

fn text(g: &TransferGraph) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "G_S(α_T = {:.6}), valid for α_T in [{:.6}, {:.6}]",
        g.alpha_t, g.interval[0], g.interval[1]
    );
    if let Some(u) = &g.undefined {
        let _ = writeln!(s, "undefined: {u}");
    }
    for a in &g.arcs {
        let _ = writeln!(
            s,
            "  face {:>3} → face {:>3}   θ = {:.4} rad ({:5.1}°)  pivot edge {}{}",
            a.from.0,
            a.to.0,
            a.theta,
            a.theta.to_degrees(),
            a.pivot_edge,
            if a.reachable {
                ""
            } else {
                "  (tip impossible: θ ≥ limit)"
            }
        );
    }
    for lp in &g.loops {
        let f: Vec<String> = lp.iter().map(|f| f.0.to_string()).collect();
        let _ = writeln!(s, "loop: {{{}}}", f.join(", "));
    }
    s
}

fn dot(g: &TransferGraph) -> String {
    let mut s = String::from("digraph G_S {\n  rankdir=LR;\n");
    let _ = writeln!(
        s,
        "  label=\"G_S(alpha_T = {:.6}), alpha_T in [{:.6}, {:.6}]\";",
        g.alpha_t, g.interval[0], g.interval[1]
    );
    for a in &g.arcs {
        let _ = writeln!(
            s,
            "  f{} -> f{} [label=\"{:.4}\"{}];",
            a.from.0,
            a.to.0,
            a.theta,
            if a.reachable { "" } else { ", style=dashed" }
        );
    }
    s.push_str("}\n");
    s
}
