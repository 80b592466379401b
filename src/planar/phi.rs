//! The paper's angles φ_cij and φ_aij (§II.A, Fig. 1) and the *view* of a face in which they are
//! read.
//!
//! For a counter-clockwise polygon v_0..v_{m−1} about O:
//! * φ_c(j) = the clockwise angle from V_jO to V_jV_{j+1} = the unsigned angle between
//!   v_j→O and v_j→v_{j+1} (the next vertex counter-clockwise);
//! * φ_a(j) = the counter-clockwise angle from V_jO to V_jV_{j−1} = the unsigned angle between
//!   v_j→O and v_j→v_{j−1}.
//!
//! With these, π/2 − φ_c(j) and π/2 − φ_a(j+1) are the angles at O between the foot of the
//! perpendicular on edge j and the vertices v_j, v_{j+1} ([`super::push`]), which is what makes
//! the paper's case bounds of f_r (Eq. 1) correct with α counter-clockwise positive.
//!
//! # Views and the paper's TABLE II
//! A [`FaceView`] is the face polygon listed in one of two senses. [`Handedness::Table`] is the
//! physical one: counter-clockwise seen from above with the part resting on the face, α
//! counter-clockwise positive. [`Handedness::Mirrored`] is the mirror image (y ↦ −y, order
//! reversed so it stays counter-clockwise): its φ_c are the table's φ_a, its edge j is the table's
//! edge −j−1, and its α is −α in the table. Condition (b) of the Lemma is condition (a) read in
//! the mirrored view.
//!
//! The paper lists each face counter-clockwise **seen from the model's +z side** (TABLE I): S1,
//! the bottom face, seen through the part from above (= our table sense), S2..S6 seen from
//! outside (= mirrored). TABLE II is φ_c in that listed order, so it is reproduced by
//! [`super::paper_handedness`]: `Table` for faces whose outward normal points to −z, `Mirrored`
//! for faces whose outward normal points to +z. A single physical sense does not reproduce it.

use nalgebra::Point2;
use serde::Serialize;
use std::f64::consts::PI;

use super::error::PlanarError;
use super::push::{push_function, PushFunction};
use crate::tolerance::Tolerances;

/// The sense in which a face polygon is read (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Handedness {
    /// Counter-clockwise seen from above with the part resting on the face (physical).
    Table,
    /// The mirror image of the table view.
    Mirrored,
}

impl Handedness {
    /// The other sense.
    pub fn flipped(self) -> Self {
        match self {
            Handedness::Table => Handedness::Mirrored,
            Handedness::Mirrored => Handedness::Table,
        }
    }

    /// α in the table = sign × α in the view.
    pub fn alpha_sign(self) -> f64 {
        match self {
            Handedness::Table => 1.0,
            Handedness::Mirrored => -1.0,
        }
    }
}

/// A minimum over the vertices of a face, with its uniqueness under `Tolerances::angle`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinPhi {
    /// The minimal value (radians).
    pub value: f64,
    /// Vertex index of the (first) minimum.
    pub index: usize,
    /// False when another vertex is within `Tolerances::angle` of the minimum.
    pub unique: bool,
    /// Every vertex within the tolerance of the minimum (the index included).
    pub ties: Vec<usize>,
}

impl MinPhi {
    fn of(values: &[f64], tol: &Tolerances) -> MinPhi {
        let (index, value) = values
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .unwrap_or((0, f64::NAN));
        let ties: Vec<usize> = (0..values.len())
            .filter(|&j| values[j] - value <= tol.angle)
            .collect();
        MinPhi {
            value,
            index,
            unique: ties.len() == 1,
            ties,
        }
    }

    /// The second smallest value minus the minimum (∞ for a single vertex).
    pub fn gap(values: &[f64]) -> f64 {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        if v.len() < 2 {
            f64::INFINITY
        } else {
            v[1] - v[0]
        }
    }
}

/// φ_c and φ_a of every vertex of a polygon (see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhiAngles {
    /// φ_c(j): unsigned angle between v_j→O and v_j→v_{j+1}.
    pub phi_c: Vec<f64>,
    /// φ_a(j): unsigned angle between v_j→O and v_j→v_{j−1}.
    pub phi_a: Vec<f64>,
}

impl PhiAngles {
    /// min_j φ_c with uniqueness.
    pub fn min_phi_c(&self, tol: &Tolerances) -> MinPhi {
        MinPhi::of(&self.phi_c, tol)
    }

    /// min_j φ_a with uniqueness.
    pub fn min_phi_a(&self, tol: &Tolerances) -> MinPhi {
        MinPhi::of(&self.phi_a, tol)
    }
}

fn unsigned_angle(u: nalgebra::Vector2<f64>, v: nalgebra::Vector2<f64>) -> f64 {
    // atan2(|u × v|, u·v) is accurate near 0 and π, unlike acos.
    (u.x * v.y - u.y * v.x).abs().atan2(u.dot(&v))
}

/// φ_c and φ_a of a counter-clockwise polygon about the origin.
///
/// Complexity: O(n).
///
/// # Example
/// ```
/// use nalgebra::Point2;
/// use sensorless::planar::phi_angles;
/// // Square about its centre: the angle at a corner between the diagonal to O and a side is π/4.
/// let s = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| Point2::new(x, y));
/// let phi = phi_angles(&s);
/// assert!(phi.phi_c.iter().all(|a| (a - std::f64::consts::FRAC_PI_4).abs() < 1e-12));
/// ```
pub fn phi_angles(polygon: &[Point2<f64>]) -> PhiAngles {
    let m = polygon.len();
    let mut phi_c = Vec::with_capacity(m);
    let mut phi_a = Vec::with_capacity(m);
    for j in 0..m {
        let v = polygon[j];
        let to_o = Point2::origin() - v;
        phi_c.push(unsigned_angle(to_o, polygon[(j + 1) % m] - v));
        phi_a.push(unsigned_angle(to_o, polygon[(j + m - 1) % m] - v));
    }
    PhiAngles { phi_c, phi_a }
}

/// A face polygon read in one sense, with its push function and φ angles in that sense.
#[derive(Debug, Clone, Serialize)]
pub struct FaceView {
    /// The sense.
    pub handedness: Handedness,
    /// The view polygon, counter-clockwise about O.
    pub polygon: Vec<Point2<f64>>,
    /// Push function of the view polygon.
    #[serde(skip)]
    pub push: PushFunction,
    /// φ angles in the view.
    pub phi: PhiAngles,
}

impl FaceView {
    /// Reads the table-frame polygon `table` in sense `handedness`.
    pub fn new(
        table: &[Point2<f64>],
        handedness: Handedness,
        tol: &Tolerances,
    ) -> Result<Self, PlanarError> {
        let m = table.len();
        let polygon: Vec<Point2<f64>> = match handedness {
            Handedness::Table => table.to_vec(),
            Handedness::Mirrored => (0..m)
                .map(|j| {
                    let p = table[(m - j) % m];
                    Point2::new(p.x, -p.y)
                })
                .collect(),
        };
        let push = push_function(&polygon, tol)?;
        let phi = phi_angles(&polygon);
        Ok(FaceView {
            handedness,
            polygon,
            push,
            phi,
        })
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.polygon.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.polygon.is_empty()
    }

    /// Table vertex index of view vertex j.
    pub fn table_vertex(&self, j: usize) -> usize {
        let m = self.len();
        match self.handedness {
            Handedness::Table => j % m,
            Handedness::Mirrored => (m - j % m) % m,
        }
    }

    /// Table edge index of view edge j (view vertices j → j+1).
    pub fn table_edge(&self, j: usize) -> usize {
        let m = self.len();
        match self.handedness {
            Handedness::Table => j % m,
            Handedness::Mirrored => (2 * m - j % m - 1) % m,
        }
    }

    /// View edge index of table edge k.
    pub fn view_edge(&self, k: usize) -> usize {
        // The map j ↦ −j−1 is an involution.
        self.table_edge(k)
    }
}

/// The Lemma's no-skip right-hand side at view vertex j: φ_c(j) + φ_a(j) + φ_c(j−1) − π.
pub(crate) fn no_skip_rhs(phi: &PhiAngles, j: usize) -> f64 {
    let m = phi.phi_c.len();
    phi.phi_c[j] + phi.phi_a[j] + phi.phi_c[(j + m - 1) % m] - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_phi_by_hand() {
        // 2a × 2b rectangle: at a corner, the diagonal to O makes atan(b/a) with the horizontal
        // side and atan(a/b) with the vertical one. Vertex 0 = (−a, −b): next vertex along the
        // bottom (horizontal) side, previous along the left (vertical) side.
        let (a, b) = (3.0, 1.0);
        let r: Vec<Point2<f64>> = [(-a, -b), (a, -b), (a, b), (-a, b)]
            .iter()
            .map(|&(x, y)| Point2::new(x, y))
            .collect();
        let phi = phi_angles(&r);
        let h = (b / a).atan();
        let v = (a / b).atan();
        let want_c = [h, v, h, v];
        let want_a = [v, h, v, h];
        for j in 0..4 {
            assert!((phi.phi_c[j] - want_c[j]).abs() < 1e-12);
            assert!((phi.phi_a[j] - want_a[j]).abs() < 1e-12);
        }
        let tol = Tolerances::default();
        let mc = phi.min_phi_c(&tol);
        assert!(!mc.unique);
        assert_eq!(mc.ties, vec![0, 2]);
    }

    #[test]
    fn mirrored_view_swaps_phi_c_and_phi_a() {
        let p: Vec<Point2<f64>> = [(-1.0, -1.0), (4.0, -0.5), (2.0, 2.0), (-1.5, 1.0)]
            .iter()
            .map(|&(x, y)| Point2::new(x, y))
            .collect();
        let tol = Tolerances::default();
        let t = FaceView::new(&p, Handedness::Table, &tol).unwrap();
        let m = FaceView::new(&p, Handedness::Mirrored, &tol).unwrap();
        for j in 0..4 {
            let k = m.table_vertex(j);
            assert!((m.phi.phi_c[j] - t.phi.phi_a[k]).abs() < 1e-12);
            assert!((m.phi.phi_a[j] - t.phi.phi_c[k]).abs() < 1e-12);
            // View edge j joins the table vertices of view vertices j and j+1.
            let e = m.table_edge(j);
            let (a, b) = (m.table_vertex(j), m.table_vertex(j + 1));
            assert!((e == a && (a + 1) % 4 == b) || (e == b && (b + 1) % 4 == a));
        }
    }
}
