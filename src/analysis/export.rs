//! The part as it rests: its mesh moved into a stable pose's table frame, or into the jaw frame
//! of a plan's final pose ([`crate::pose`] defines both), written as a mesh file that opens in a
//! viewer or a simulator as is (`sensorless export`).

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::Serialize;

use crate::hull::FaceId;
use crate::mesh::{write_mesh_file, Units};
use crate::part::Part;
use crate::plan::{symmetry_of, PlanOptions};
use crate::pose::EdgeId;
use crate::pose::{transform_point, Stability, Transform};
use crate::tip::Tilts;

use super::{verified_shortest, ToleranceInfo, SCHEMA_VERSION};

/// Which pose to export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseChoice {
    /// Resting on this stable face, in its table frame.
    Face(FaceId),
    /// The final pose of the shortest plan, in the jaw frame of its edge along the jaw.
    PlanFinal,
}

/// The frame the exported mesh is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// The face's table frame: z up, the table z = 0, the origin below the centre of mass.
    Table,
    /// The jaw frame of `edge`: the table z = 0, the jaw's face y = 0, the resting face in y ≥ 0.
    Jaw,
}

/// The `export --json` document.
#[derive(Debug, Clone, Serialize)]
pub struct ExportReport {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The part.
    pub path: String,
    /// The mesh written.
    pub output: PathBuf,
    /// The resting face.
    pub face: FaceId,
    /// The edge along the jaw (jaw frame only).
    pub edge: Option<EdgeId>,
    /// The frame of the written coordinates.
    pub frame: Frame,
    /// The transform from the part frame applied to every vertex.
    pub transform: Transform,
    /// The part's units (unchanged by the transform).
    pub units: Units,
    /// Vertices written.
    pub vertices: usize,
    /// Triangles written.
    pub triangles: usize,
    /// The tolerances and the device (the device matters for the plan's final pose).
    pub tolerances: ToleranceInfo,
}

/// Moves `part`'s mesh into the pose `choice` and writes it to `output` (format by extension,
/// [`write_mesh_file`]); `options` plan the final pose of [`PoseChoice::PlanFinal`].
///
/// Errors, as text: the face is not a stable pose of the part, no plan found, or the file
/// cannot be written.
pub fn export_pose(
    part: &Part,
    choice: PoseChoice,
    options: &PlanOptions,
    output: &Path,
) -> Result<ExportReport, String> {
    let land = part.landscape();
    let (face, edge, frame, transform) = match choice {
        PoseChoice::Face(face) => {
            let stable: Vec<usize> = land
                .faces
                .iter()
                .filter(|f| f.stability != Stability::Unstable)
                .map(|f| f.face.0)
                .collect();
            let Some(rf) = land
                .faces
                .get(face.0)
                .filter(|f| f.stability != Stability::Unstable)
            else {
                return Err(format!(
                    "face {} is not a resting face of this part (its stable, marginal and shallow faces, as \
                     `analyze` lists them: {stable:?})",
                    face.0
                ));
            };
            (face, None, Frame::Table, rf.table_transform(&land.com))
        }
        PoseChoice::PlanFinal => {
            let group = symmetry_of(&land);
            let tilts = Tilts::new(&land, &options.device);
            let (_, f) = verified_shortest(&tilts, &group, options)
                .map_err(|e| format!("{e}, so no final pose; export a stable face instead"))?;
            (f.face, Some(f.edge), Frame::Jaw, f.transform)
        }
    };
    let vertices: Vec<Point3<f64>> = part
        .mesh
        .vertices
        .iter()
        .map(|p| transform_point(&transform, p))
        .collect();
    let header = format!(
        "sensorless export of {}: resting on hull face {}{}, {} frame (z up, the table at z = 0)",
        part.mesh.path.display(),
        face.0,
        edge.map_or(String::new(), |e| format!(
            " with edge {e} along the jaw (the jaw's face at y = 0)"
        )),
        match frame {
            Frame::Table => "table",
            Frame::Jaw => "jaw",
        }
    );
    write_mesh_file(output, &vertices, &part.mesh.triangles, &header)
        .map_err(|e| format!("writing {}: {e}", output.display()))?;
    Ok(ExportReport {
        schema_version: SCHEMA_VERSION,
        path: part.mesh.path.display().to_string(),
        output: output.to_path_buf(),
        face,
        edge,
        frame,
        transform,
        units: part.mesh.units,
        vertices: vertices.len(),
        triangles: part.mesh.triangles.len(),
        tolerances: ToleranceInfo::of(part, &options.device),
    })
}
