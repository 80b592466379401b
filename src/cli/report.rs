//! `sensorless report`: the HTML review report of one part.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result};

use sensorless::analysis::{analyze_with, review_document};
use sensorless::report::part_report;

use super::args::ReportArgs;

pub fn run(a: &ReportArgs) -> Result<ExitCode> {
    let (options, analyze) = a.analyze.options()?;
    let path = &a.analyze.part.path;
    let Some(part) = super::load_part(path, &options, a.analyze.json)? else {
        return Ok(ExitCode::from(1));
    };
    let analysis = analyze_with(&part, &analyze);
    let doc = review_document(
        &part,
        path,
        &analyze,
        analysis,
        a.alpha_t.map(f64::to_radians),
    );
    let html = part_report(&doc, &part.hull);
    sensorless::output::write_atomically(&a.output, |w| w.write_all(html.as_bytes()))
        .with_context(|| format!("writing the report {}", a.output.display()))?;
    if a.analyze.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!(
            "wrote {} ({} bytes): the review report of {}",
            a.output.display(),
            html.len(),
            path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
