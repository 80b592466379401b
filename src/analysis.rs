//! The `analyze` document: everything `sensorless` knows about one part, as one serialisable value.
//!
//! [`analyze`] runs every stage on a [`Part`] and returns an [`Analysis`], whose JSON form is the
//! versioned schema documented in `docs/schema.md` ([`SCHEMA_VERSION`]). The human summary
//! ([`crate::report`]) is a view of the same value, so the two never disagree.
//!
//! Conventions: angles in radians, lengths in the part's units, part-frame coordinates unless a field
//! says "table frame" (see [`crate::pose`] for how a face's table frame is fixed).

use std::path::Path;

use serde::Serialize;

use crate::hull::FaceId;
use crate::mesh::Units;
use crate::part::{Part, PartError, PartOptions};
use crate::pose::Stability;
use crate::tip::tip_edges;

/// Version of the JSON schema of [`Analysis`] and [`ErrorDocument`].
pub const SCHEMA_VERSION: u32 = 1;

/// The whole analysis of one part.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// Always [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The input.
    pub part: PartInfo,
    /// Mass properties.
    pub mass: MassInfo,
    /// The convex hull.
    pub hull: HullInfo,
    /// Stable (and marginal) resting faces, by decreasing solid-angle probability.
    pub stable_poses: Vec<PoseInfo>,
    /// Tipping data for every edge of every stable face.
    pub tipping: Vec<TippingInfo>,
    /// Non-fatal findings.
    pub warnings: Vec<String>,
}

/// Tipping about each edge of one stable face.
#[derive(Debug, Clone, Serialize)]
pub struct TippingInfo {
    /// The resting face.
    pub face: FaceId,
    /// Per edge of its table-frame polygon.
    pub edges: Vec<TipEdgeInfo>,
}

/// Tipping about one edge (see [`crate::tip`]).
#[derive(Debug, Clone, Serialize)]
pub struct TipEdgeInfo {
    /// Edge index in the face's table-frame polygon.
    pub edge: usize,
    /// Transitional angle atan(d/h).
    pub theta: f64,
    /// Largest physically possible tilt about the edge.
    pub limit: f64,
    /// θ < limit: tipping over this edge is possible.
    pub reachable: bool,
    /// Where the part rests after tipping past θ.
    pub destination: Destination,
}

/// A landing place.
#[derive(Debug, Clone, Serialize)]
pub struct Destination {
    /// Stable face (null when the landing is undecided).
    pub face: Option<FaceId>,
    /// Edge of that face along the jaw line afterwards (null if none is).
    pub edge: Option<usize>,
    /// Polar angle of the jaw line's edge normal in the face's table frame.
    pub turn: Option<f64>,
    /// The part rolled on after landing on the face across the pivot.
    pub rolled_on: bool,
}

/// The input file and mesh.
#[derive(Debug, Clone, Serialize)]
pub struct PartInfo {
    /// File path as given.
    pub path: String,
    /// Length unit.
    pub units: Units,
    /// Welded vertices.
    pub n_vertices: usize,
    /// Triangles.
    pub n_triangles: usize,
    /// Closed shells.
    pub shells: usize,
}

/// Mass properties (uniform density unless `com_source` is `given`).
#[derive(Debug, Clone, Serialize)]
pub struct MassInfo {
    /// Volume.
    pub volume: f64,
    /// Centre of mass.
    pub center_of_mass: [f64; 3],
    /// `uniform_density` or `given` (`--com`).
    pub com_source: &'static str,
    /// Inertia tensor about the centre of mass, unit density, row-major.
    pub inertia: [[f64; 3]; 3],
    /// Principal moments, ascending.
    pub principal_moments: [f64; 3],
    /// Principal axes (unit vectors), matching `principal_moments`.
    pub principal_axes: [[f64; 3]; 3],
}

/// Convex hull summary.
#[derive(Debug, Clone, Serialize)]
pub struct HullInfo {
    /// Hull vertices.
    pub n_vertices: usize,
    /// Merged planar faces.
    pub n_faces: usize,
    /// Triangles before merging.
    pub n_triangles: usize,
    /// Hull volume.
    pub volume: f64,
}

/// One resting face.
#[derive(Debug, Clone, Serialize)]
pub struct PoseInfo {
    /// Hull face id.
    pub face: FaceId,
    /// Outward normal, part frame.
    pub normal: [f64; 3],
    /// Probabilities of coming to rest on this face.
    pub probability: Option<serde_json::Value>,
    /// Height of the centre of mass.
    pub com_height: f64,
    /// Distance from the projected centre of mass to the nearest edge.
    pub stability_margin: f64,
    /// Smallest transitional angle atan(d/h) over the edges.
    pub min_tip_angle: f64,
    /// The centre of mass projects within tolerance of an edge.
    pub marginal: bool,
    /// Face polygon in its table frame, counter-clockwise seen from above, origin at the projected
    /// centre of mass.
    pub polygon: Vec<[f64; 2]>,
}

/// The document written instead of an [`Analysis`] when a part is rejected.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorDocument {
    /// Always [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The input.
    pub part: ErrorPart,
    /// What went wrong.
    pub error: ErrorInfo,
}

/// The rejected input.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorPart {
    /// File path as given.
    pub path: String,
}

/// A typed error in a document.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorInfo {
    /// Stable snake_case error kind (e.g. `open_mesh`, `truncated`, `flat_hull`).
    pub kind: String,
    /// Human-readable message naming the file and the defect.
    pub message: String,
}

impl ErrorDocument {
    /// The document for `error` on `path`.
    pub fn new(path: &Path, error: &PartError) -> Self {
        ErrorDocument {
            schema_version: SCHEMA_VERSION,
            part: ErrorPart {
                path: path.display().to_string(),
            },
            error: ErrorInfo {
                kind: error.kind().to_string(),
                message: error.to_string(),
            },
        }
    }
}

/// Reads and analyses the part at `path`.
pub fn analyze_file(path: &Path, options: &PartOptions) -> Result<Analysis, PartError> {
    let part = Part::load(path, options)?;
    Ok(analyze(&part))
}

/// Analyses a loaded part.
pub fn analyze(part: &Part) -> Analysis {
    let land = part.landscape();
    let m = &part.mass;
    let mut warnings = part.mesh.warnings.clone();
    let mut stable_poses: Vec<PoseInfo> = land
        .faces
        .iter()
        .filter(|rf| rf.stability != Stability::Unstable)
        .map(|rf| PoseInfo {
            face: rf.face,
            normal: rf.normal.into(),
            probability: None,
            com_height: rf.com_height,
            stability_margin: rf.stability_margin(),
            min_tip_angle: rf.min_tip_angle(),
            marginal: rf.stability == Stability::Marginal,
            polygon: rf.polygon.iter().map(|p| [p.x, p.y]).collect(),
        })
        .collect();
    for p in stable_poses.iter().filter(|p| p.marginal) {
        warnings.push(format!(
            "face {} is marginal: the centre of mass projects {:.3e} from its nearest edge",
            p.face.0, p.stability_margin
        ));
    }
    stable_poses.sort_by_key(|p| p.face);
    let tipping = land
        .faces
        .iter()
        .filter(|rf| rf.stability == Stability::Stable)
        .map(|rf| TippingInfo {
            face: rf.face,
            edges: tip_edges(&land, rf.face)
                .into_iter()
                .map(|t| TipEdgeInfo {
                    edge: t.edge,
                    theta: t.theta,
                    limit: t.limit,
                    reachable: t.reachable,
                    destination: Destination {
                        face: t.destination.face,
                        edge: t.destination.edge,
                        turn: t.destination.turn,
                        rolled_on: t.destination.rolled_on,
                    },
                })
                .collect(),
        })
        .collect();
    Analysis {
        schema_version: SCHEMA_VERSION,
        part: PartInfo {
            path: part.mesh.path.display().to_string(),
            units: part.mesh.units,
            n_vertices: part.mesh.vertices.len(),
            n_triangles: part.mesh.triangles.len(),
            shells: part.mesh.shells,
        },
        mass: MassInfo {
            volume: m.volume,
            center_of_mass: m.center_of_mass.coords.into(),
            com_source: if m.com_overridden {
                "given"
            } else {
                "uniform_density"
            },
            inertia: m.inertia.transpose().into(),
            principal_moments: m.principal_moments.into(),
            principal_axes: m.principal_axes.transpose().into(),
        },
        hull: HullInfo {
            n_vertices: part.hull.vertices.len(),
            n_faces: part.hull.faces.len(),
            n_triangles: part.hull.n_triangles,
            volume: part.hull.volume,
        },
        stable_poses,
        tipping,
        warnings,
    }
}
