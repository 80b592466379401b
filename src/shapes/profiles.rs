//! Non-convex parts: extrusions of orthogonal polygons drawn in the `(x, z)` plane (the part's
//! side view) along `0 ≤ y ≤ depth`, with closed-form facts from composite areas.
//!
//! Every one of them has a convex hull whose section is the hull of the profile, plus the two end
//! caps. Both caps are stable (the centroid of a region lies strictly inside its convex hull);
//! each other hull face is a rectangle `depth` wide whose stability is a condition on the
//! section's centroid, stated per shape.

use super::build::{loft, Embed};
use super::{positive, Known, MassSource, Parameters, Shape, ShapesError};

/// `Some(a < b)`, or `None` for a tie (the centre projecting exactly onto a face's edge).
fn less(a: f64, b: f64) -> Option<bool> {
    if a == b {
        None
    } else {
        Some(a < b)
    }
}

/// Parameter of the foot of the perpendicular from `g` onto the line `p → q`.
fn foot_parameter(g: [f64; 2], p: [f64; 2], q: [f64; 2]) -> f64 {
    let d = [q[0] - p[0], q[1] - p[1]];
    ((g[0] - p[0]) * d[0] + (g[1] - p[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1])
}

/// Whether the foot parameter `t` is strictly inside the segment; `None` at an end.
fn inside_segment(t: f64) -> Option<bool> {
    Some(less(0.0, t)? && less(t, 1.0)?)
}

/// `base` plus the faces whose condition holds, or `None` when any condition is a tie.
fn count(base: usize, conditions: &[(usize, Option<bool>)]) -> Option<usize> {
    conditions.iter().try_fold(base, |n, &(faces, holds)| {
        Some(n + if holds? { faces } else { 0 })
    })
}

fn extrude(
    shape: &'static str,
    profile: &[[f64; 2]],
    depth: f64,
) -> Result<super::build::RawMesh, ShapesError> {
    loft(profile, profile, depth, Embed::SideView).ok_or(ShapesError::Profile { shape })
}

fn too_thick(
    shape: &'static str,
    parameter: &'static str,
    value: f64,
    requirement: &'static str,
) -> ShapesError {
    ShapesError::InvalidParameter {
        shape,
        parameter,
        value,
        requirement,
    }
}

/// An L-bracket: legs of length `leg_x` along `x` and `leg_z` along `z`, both `thickness` thick,
/// meeting at the origin, extruded over `0 ≤ y ≤ depth`. Profile
/// `(0,0), (leg_x,0), (leg_x,t), (t,t), (t,leg_z), (0,leg_z)`.
///
/// Known, by composite areas (the rectangles `[0,leg_x]×[0,t]` and `[0,t]×[t,leg_z]`): area
/// `A = leg_x·t + t·(leg_z − t)`, centroid `x_c = (leg_x²·t/2 + t²(leg_z − t)/2) / A`,
/// `z_c = (leg_x·t²/2 + t(leg_z² − t²)/2) / A`; volume `A·depth`, centre `(x_c, depth/2, z_c)`.
///
/// Hull section: `(0,0), (leg_x,0), (leg_x,t), (t,leg_z), (0,leg_z)`. Stable: both caps, the
/// bottom and the back always; the end of the `x` leg iff `z_c < t`; the end of the `z` leg iff
/// `x_c < t`; the slanted hull face from `(leg_x,t)` to `(t,leg_z)` iff the foot of the
/// perpendicular from the centroid falls strictly inside it. Rotation group: order 2 when the legs
/// are equal (a half turn about the diagonal axis swaps them and the caps), else 1.
pub fn l_bracket(leg_x: f64, leg_z: f64, thickness: f64, depth: f64) -> Result<Shape, ShapesError> {
    const S: &str = "l_bracket";
    let a = positive(S, "leg_x", leg_x)?;
    let b = positive(S, "leg_z", leg_z)?;
    let t = positive(S, "thickness", thickness)?;
    let d = positive(S, "depth", depth)?;
    if t >= a.min(b) {
        return Err(too_thick(S, "thickness", t, "less than both legs"));
    }
    let profile = [[0.0, 0.0], [a, 0.0], [a, t], [t, t], [t, b], [0.0, b]];
    let mesh = extrude(S, &profile, d)?;
    let area = a * t + t * (b - t);
    let xc = (a * a * t / 2.0 + t * t * (b - t) / 2.0) / area;
    let zc = (a * t * t / 2.0 + t * (b * b - t * t) / 2.0) / area;
    let s = foot_parameter([xc, zc], [a, t], [t, b]);
    let stable = count(
        4,
        &[(1, less(zc, t)), (1, less(xc, t)), (1, inside_segment(s))],
    );
    let order = if a == b { 2 } else { 1 };
    let known = Known {
        volume: area * d,
        center_of_mass: [xc, d / 2.0, zc],
        mass_source: MassSource::Derived,
        stable_faces: stable,
        rotation_group_order: Some(order),
        note: format!(
            "composite of [0,leg_x]x[0,t] and [0,t]x[t,leg_z]: area {area}, section centroid ({xc}, \
             {zc}); hull faces: caps, bottom, back always stable; x-leg end stable iff z_c < t \
             ({}), z-leg end iff x_c < t ({}), slant iff its foot parameter {s} is in (0,1); \
             rotation group order {order} (a half turn about the diagonal needs equal legs).",
            zc < t,
            xc < t
        ),
    };
    let params = Parameters::lengths(&[("leg_x", a), ("leg_z", b), ("thickness", t), ("depth", d)]);
    Ok(Shape {
        name: S.into(),
        parameters: params,
        vertices: mesh.0,
        triangles: mesh.1,
        known,
    })
}

/// A T-profile: a flange `flange_width × flange_thickness` on top of a stem `stem_width` wide,
/// total height `height`, symmetric about `x = 0`, standing on the stem's foot at `z = 0`,
/// extruded over `0 ≤ y ≤ depth`.
///
/// Known, by composite areas (stem `stem_width × (height − flange_thickness)`, flange): area `A`,
/// `x_c = 0`, `z_c = (w·tf·(H − tf/2) + ts·(H − tf)²/2) / A`; volume `A·depth`.
///
/// Hull section: the stem's foot, the two slants up to the flange's lower corners, the flange's
/// sides and its top. Stable: caps, foot and top always; the two flange sides iff
/// `z_c > H − tf`; the two slants iff the foot of the perpendicular from the centroid falls
/// strictly inside them. Rotation group: order 2 (the half turn about the vertical axis through
/// the centre of mass: the section's mirror line combined with swapping the caps).
pub fn t_profile(
    flange_width: f64,
    flange_thickness: f64,
    stem_width: f64,
    height: f64,
    depth: f64,
) -> Result<Shape, ShapesError> {
    const S: &str = "t_profile";
    let w = positive(S, "flange_width", flange_width)?;
    let tf = positive(S, "flange_thickness", flange_thickness)?;
    let ts = positive(S, "stem_width", stem_width)?;
    let h = positive(S, "height", height)?;
    let d = positive(S, "depth", depth)?;
    if ts >= w {
        return Err(too_thick(S, "stem_width", ts, "less than flange_width"));
    }
    if tf >= h {
        return Err(too_thick(S, "flange_thickness", tf, "less than height"));
    }
    let (hw, hs, hf) = (w / 2.0, ts / 2.0, h - tf);
    let profile = [
        [-hs, 0.0],
        [hs, 0.0],
        [hs, hf],
        [hw, hf],
        [hw, h],
        [-hw, h],
        [-hw, hf],
        [-hs, hf],
    ];
    let mesh = extrude(S, &profile, d)?;
    let area = w * tf + ts * hf;
    let zc = (w * tf * (h - tf / 2.0) + ts * hf * hf / 2.0) / area;
    let s = foot_parameter([0.0, zc], [hs, 0.0], [hw, hf]);
    let stable = count(4, &[(2, less(hf, zc)), (2, inside_segment(s))]);
    let known = Known {
        volume: area * d,
        center_of_mass: [0.0, d / 2.0, zc],
        mass_source: MassSource::Derived,
        stable_faces: stable,
        rotation_group_order: Some(2),
        note: format!(
            "composite of stem ts x (H - tf) and flange w x tf: area {area}, section centroid (0, \
             {zc}); hull faces: caps, foot, top always stable; flange sides iff z_c > H - tf ({}); \
             slants iff their foot parameter {s} is in (0,1); rotation group order 2 (half turn \
             about the vertical axis).",
            zc > hf
        ),
    };
    let params = Parameters::lengths(&[
        ("flange_width", w),
        ("flange_thickness", tf),
        ("stem_width", ts),
        ("height", h),
        ("depth", d),
    ]);
    Ok(Shape {
        name: S.into(),
        parameters: params,
        vertices: mesh.0,
        triangles: mesh.1,
        known,
    })
}

/// A staircase block: `steps` columns of width `tread`, column `k` (from `x = 0`) of height
/// `(steps − k)·rise`, extruded over `0 ≤ y ≤ depth`.
///
/// Known: area `tread·rise·n(n+1)/2`; summing the columns (`Σm = n(n+1)/2`,
/// `Σm² = n(n+1)(2n+1)/6`) gives the centroid `x_c = tread·(2n+1)/6`, `z_c = rise·(2n+1)/6`.
///
/// Hull section: `(0,0), (n·tread,0), (n·tread,rise), (tread,n·rise), (0,n·rise)` (the outer step
/// corners all lie on `x/tread + z/rise = n + 1`). Stable: caps, bottom and back always; the
/// low end and the top iff `(2n+1)/6 < 1`, i.e. `n ≤ 2`; the slanted face iff the foot of the
/// perpendicular from the centroid falls strictly inside it. Rotation group: order 2 when
/// `tread == rise` (the section is symmetric about `x = z`), else 1.
pub fn stepped_block(
    steps: usize,
    tread: f64,
    rise: f64,
    depth: f64,
) -> Result<Shape, ShapesError> {
    const S: &str = "stepped_block";
    if steps < 2 {
        return Err(too_thick(
            S,
            "steps",
            steps as f64,
            "at least 2 (one step is a box)",
        ));
    }
    let tr = positive(S, "tread", tread)?;
    let ri = positive(S, "rise", rise)?;
    let d = positive(S, "depth", depth)?;
    let n = steps;
    let nf = n as f64;
    let mut profile = vec![[0.0, 0.0]];
    for k in (1..=n).rev() {
        profile.push([k as f64 * tr, (n - k) as f64 * ri]);
        profile.push([k as f64 * tr, (n - k + 1) as f64 * ri]);
    }
    profile.push([0.0, nf * ri]);
    let mesh = extrude(S, &profile, d)?;
    let area = tr * ri * nf * (nf + 1.0) / 2.0;
    let ratio = (2.0 * nf + 1.0) / 6.0;
    let (xc, zc) = (tr * ratio, ri * ratio);
    let s = foot_parameter([xc, zc], [nf * tr, ri], [tr, nf * ri]);
    // (2n+1)/6 is never 1 for an integer n, so the end faces are never a tie.
    let ends = n <= 2;
    let stable = count(4, &[(2, Some(ends)), (1, inside_segment(s))]);
    let order = if tr == ri { 2 } else { 1 };
    let known = Known {
        volume: area * d,
        center_of_mass: [xc, d / 2.0, zc],
        mass_source: MassSource::Derived,
        stable_faces: stable,
        rotation_group_order: Some(order),
        note: format!(
            "columns of heights n..1 rises: area tread rise n(n+1)/2, section centroid (2n+1)/6 \
             (tread, rise) = ({xc}, {zc}); hull faces: caps, bottom, back always stable; low end \
             and top iff n <= 2 ({ends}); slant iff its foot parameter {s} is in (0,1); rotation \
             group order {order} (the x = z mirror needs tread == rise)."
        ),
    };
    let params = Parameters::default().with_integer("steps", n as u64);
    let lengths = Parameters::lengths(&[("tread", tr), ("rise", ri), ("depth", d)]);
    Ok(Shape {
        name: S.into(),
        parameters: Parameters([params.0, lengths.0].concat()),
        vertices: mesh.0,
        triangles: mesh.1,
        known,
    })
}
