//! The error type of [`crate::planar`].

use thiserror::Error;

/// Why a polygon cannot be analysed. Outcomes such as "the Lemma fails" or "no plan" are not
/// errors: they are fields of the results.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanarError {
    /// Fewer than three vertices. Cause: a degenerate face. Fix: pass a hull face polygon.
    #[error("polygon has {count} vertices, at least 3 are needed")]
    TooFewVertices {
        /// Number of vertices given.
        count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("polygon vertex {vertex} is not finite")]
    NonFinite {
        /// Offending vertex index.
        vertex: usize,
    },
    /// The polygon is not strictly convex and counter-clockwise at a vertex (robust `orient2d`).
    /// Cause: clockwise input, a reflex or collinear vertex. Fix: pass a convex hull,
    /// counter-clockwise, with collinear vertices removed.
    #[error("polygon is not strictly convex counter-clockwise at vertex {vertex} (orient2d = {orient:e})")]
    NotConvex {
        /// Vertex at which the turn is not strictly left.
        vertex: usize,
        /// The `orient2d` value of (previous, vertex, next).
        orient: f64,
    },
    /// The origin (the projected centre of mass) is not strictly inside. Cause: an unstable
    /// face. Fix: analyse only stable resting faces.
    #[error("the projected centre of mass is not strictly inside edge {edge} (signed distance {distance:e})")]
    OriginOutside {
        /// Edge whose inner side does not contain the origin.
        edge: usize,
        /// Signed distance from the origin to the edge line, positive inside.
        distance: f64,
    },
    /// Every edge is marginal or unstable within the tolerances, so no push outcome is decided.
    #[error("no edge is stable beyond the angle tolerance")]
    NoStableEdge,
    /// Inputs of different lengths were passed together.
    #[error("{what}: expected {expected} entries, got {got}")]
    LengthMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        got: usize,
    },
}
