//! `sensorless margin`: the robustness margins of one plan of one part.

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::{anyhow, Result};

use sensorless::analysis::{margin_report, MarginReport};
use sensorless::margin::MarginOptions;
use sensorless::plan::PlanOptions;
use sensorless::report::{render_margins, render_steps, render_tolerances};

use super::args::MarginArgs;

pub fn run(a: &MarginArgs) -> Result<ExitCode> {
    let options = a.part.options()?;
    let plan_options = PlanOptions::default().device(a.device.device()?);
    plan_options.validate().map_err(|e| anyhow!("{e}"))?;
    let Some(part) = super::load_part(&a.part.path, &options, a.json)? else {
        return Ok(ExitCode::from(1));
    };
    let steps = match &a.plan {
        Some(file) => Some((super::read_plan(file)?.steps, file.display().to_string())),
        None => None,
    };
    let margin = MarginOptions::default().vertex_weight(a.vertex_weight);
    let doc = margin_report(&part, &plan_options, steps, &margin)
        .map_err(|e| anyhow!("{}: {e}", a.part.path.display()))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print!(
            "{}{}",
            render_tolerances(&doc.tolerances, part.mesh.units.name()),
            human(&doc, part.mesh.units.name())
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn human(doc: &MarginReport, units: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: plan ({}) of {}",
        doc.path,
        doc.plan_source,
        render_steps(&doc.steps)
    );
    if let Some(reason) = &doc.margin.reason {
        let _ = writeln!(s, "no margin: {reason}");
    }
    s.push_str(&render_margins(&doc.margin, units));
    if let Some(mc) = &doc.margin.monte_carlo {
        let _ = writeln!(
            s,
            "Monte Carlo, {} draws each: {:.1} % succeed with errors at {}× the margin, {:.1} % fail at {}×",
            mc.draws,
            100.0 * mc.inside_success_rate,
            mc.inside_factor,
            100.0 * mc.outside_failure_rate,
            mc.outside_factor
        );
    }
    s
}
