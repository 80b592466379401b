//! `sensorless graph`: the Stable-state Transference Graph G_S(α_T) as text, DOT or JSON.

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::{bail, Result};

use sensorless::analysis::graph_report;
use sensorless::transfer::TransferGraph;

use super::args::GraphArgs;

pub fn run(g: &GraphArgs) -> Result<ExitCode> {
    let options = g.part.options()?;
    let Some(part) = super::load_part(&g.part.path, &options, g.json)? else {
        return Ok(ExitCode::from(1));
    };
    let device = g.device.device()?;
    let asked = g.alpha_t.map(f64::to_radians);
    let report = match graph_report(&part, &device, asked) {
        Ok(r) => r,
        Err(e) => bail!("{}: {e}", g.part.path.display()),
    };
    if g.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else if g.dot {
        print!("{}", dot(&report.graph));
    } else {
        print!("{}", text(&report.graph, asked));
    }
    Ok(ExitCode::SUCCESS)
}

/// The graph in words; `asked` is the α_T given with `--alpha-t` (in radians here), printed as given:
/// the graph's own `alpha_t` is the centre of the interval it holds on.
fn text(g: &TransferGraph, asked: Option<f64>) -> String {
    let mut s = String::new();
    let [lo, hi] = g.interval;
    let deg = |a: f64| format!("{:.3}° ({a:.6} rad)", a.to_degrees());
    let _ = writeln!(
        s,
        "G_S(α_T) at α_T = {}{}; the same graph holds for every α_T in [{}, {}]",
        deg(asked.unwrap_or(g.alpha_t)),
        if asked.is_some() {
            ", as asked"
        } else {
            ", the centre of the interval the paper's Theorem chooses (or the one holding 0)"
        },
        deg(lo),
        deg(hi)
    );
    let _ = writeln!(
        s,
        "(α_T: the turn of the jaw, counter-clockwise seen from above from its direction after the \
         Orientation-fixed Strategy, of the push that sets the edge each face tips over; θ: the \
         tilt that moves the part from a face to the next)"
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
