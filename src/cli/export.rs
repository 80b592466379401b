//! `sensorless export`: the part as it rests, as a mesh file.

use std::process::ExitCode;

use anyhow::{anyhow, Result};

use sensorless::analysis::{export_pose, ExportReport, Frame, PoseChoice};
use sensorless::hull::FaceId;
use sensorless::plan::PlanOptions;

use super::args::ExportArgs;

pub fn run(a: &ExportArgs) -> Result<ExitCode> {
    let options = a.part.options()?;
    let plan_options = PlanOptions::default().device(a.device.device()?);
    plan_options.validate().map_err(|e| anyhow!("{e}"))?;
    let Some(part) = super::load_part(&a.part.path, &options, a.json)? else {
        return Ok(ExitCode::from(1));
    };
    let choice = a
        .pose
        .map_or(PoseChoice::PlanFinal, |f| PoseChoice::Face(FaceId(f)));
    let doc = export_pose(&part, choice, &plan_options, &a.output)
        .map_err(|e| anyhow!("{}: {e}", a.part.path.display()))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!("{}", human(&doc));
    }
    Ok(ExitCode::SUCCESS)
}

fn human(doc: &ExportReport) -> String {
    let pose = match (doc.frame, doc.edge) {
        (Frame::Jaw, Some(e)) => format!(
            "the plan's final pose: face {} on the table, edge {e} against the jaw; jaw frame: \
             x along that edge, the jaw's face the plane y = 0 with the resting face in y ≥ 0",
            doc.face.0
        ),
        _ => format!(
            "resting on face {}; table frame: the origin below the centre of mass",
            doc.face.0
        ),
    };
    format!(
        "wrote {} ({} vertices, {} triangles, units {}): {pose}; z up, the table at z = 0",
        doc.output.display(),
        doc.vertices,
        doc.triangles,
        doc.units.name()
    )
}
