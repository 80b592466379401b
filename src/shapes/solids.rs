//! Convex analytic solids and their closed-form facts.

use std::f64::consts::SQRT_2;

use super::build::{loft, pyramid, regular_polygon, unit_circle, Embed, RawMesh};
use super::{positive, Known, MassSource, Parameters, Shape, ShapesError};

fn derived(
    volume: f64,
    center_of_mass: [f64; 3],
    stable_faces: Option<usize>,
    rotation_group_order: Option<usize>,
    note: String,
) -> Known {
    Known {
        volume,
        center_of_mass,
        mass_source: MassSource::Derived,
        stable_faces,
        rotation_group_order,
        note,
    }
}

fn shape(
    name: String,
    parameters: Parameters,
    (vertices, triangles): RawMesh,
    known: Known,
) -> Shape {
    Shape {
        name,
        parameters,
        vertices,
        triangles,
        known,
    }
}

/// A convex polygon given counter-clockwise cannot fail ear clipping; this names the constructor
/// if it ever does.
fn profile_ok(mesh: Option<RawMesh>, shape: &'static str) -> Result<RawMesh, ShapesError> {
    mesh.ok_or(ShapesError::Profile { shape })
}

fn rectangle(a: f64, b: f64) -> Vec<[f64; 2]> {
    vec![[0.0, 0.0], [a, 0.0], [a, b], [0.0, b]]
}

/// A cube of edge `side` spanning `[0, side]³`.
///
/// Known: volume `side³`, centre `side/2·(1,1,1)`, 6 stable faces (the centre projects onto each
/// face's centre), rotation group of order 24 (the octahedral group).
///
/// ```
/// let c = sensorless::shapes::cube(2.0).unwrap();
/// assert_eq!(c.known.volume, 8.0);
/// assert_eq!(c.known.rotation_group_order, Some(24));
/// ```
pub fn cube(side: f64) -> Result<Shape, ShapesError> {
    let s = positive("cube", "side", side)?;
    let mesh = profile_ok(
        loft(&rectangle(s, s), &rectangle(s, s), s, Embed::Upright),
        "cube",
    )?;
    let known = derived(
        s * s * s,
        [s / 2.0; 3],
        Some(6),
        Some(24),
        "volume side^3; centre of mass at the centre; every face is stable because the centre \
         projects onto the face's centre; rotation group: the octahedral group O, order 24."
            .into(),
    );
    Ok(shape(
        "cube".into(),
        Parameters::lengths(&[("side", s)]),
        mesh,
        known,
    ))
}

/// A rectangular box spanning `[0,a]×[0,b]×[0,c]` (named `box_` because `box` is reserved).
///
/// Known: volume `abc`, centre `(a,b,c)/2`, 6 stable faces, rotation group of order 4 (all edges
/// different: D2), 8 (two equal: D4 about the odd axis) or 24 (a cube).
pub fn box_(a: f64, b: f64, c: f64) -> Result<Shape, ShapesError> {
    let a = positive("box", "a", a)?;
    let b = positive("box", "b", b)?;
    let c = positive("box", "c", c)?;
    let mesh = profile_ok(
        loft(&rectangle(a, b), &rectangle(a, b), c, Embed::Upright),
        "box",
    )?;
    let equal_pairs = [a == b, b == c, a == c].iter().filter(|&&e| e).count();
    let (order, group) = match equal_pairs {
        0 => (4, "D2 (three 2-fold axes along the edges)"),
        1 => (
            8,
            "D4 (a 4-fold axis along the distinct edge, four 2-fold axes across it)",
        ),
        _ => (24, "O (the box is a cube)"),
    };
    let known = derived(
        a * b * c,
        [a / 2.0, b / 2.0, c / 2.0],
        Some(6),
        Some(order),
        format!(
            "volume a*b*c; centre of mass at the centre; every face is stable because the centre \
             projects onto the face's centre; rotation group {group}, order {order}."
        ),
    );
    Ok(shape(
        format!("box_{a}x{b}x{c}"),
        Parameters::lengths(&[("a", a), ("b", b), ("c", c)]),
        mesh,
        known,
    ))
}

/// The regular tetrahedron of edge `edge` with vertices `k·(1,1,1), k·(1,−1,−1), k·(−1,1,−1),
/// k·(−1,−1,1)`, `k = edge / (2√2)`, so its centre of mass is the origin.
///
/// Known: volume `edge³ / (6√2)`, 4 stable faces (the centre projects onto each face's
/// centroid), rotation group of order 12 (the tetrahedral group T).
pub fn regular_tetrahedron(edge: f64) -> Result<Shape, ShapesError> {
    let e = positive("regular_tetrahedron", "edge", edge)?;
    let k = e / (2.0 * SQRT_2);
    let vertices = vec![
        nalgebra::Point3::new(k, k, k),
        nalgebra::Point3::new(k, -k, -k),
        nalgebra::Point3::new(-k, k, -k),
        nalgebra::Point3::new(-k, -k, k),
    ];
    // Each face listed counter-clockwise seen from the side away from the fourth vertex.
    let triangles = vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
    let known = derived(
        e * e * e / (6.0 * SQRT_2),
        [0.0; 3],
        Some(4),
        Some(12),
        "alternate vertices of a cube of edge edge/sqrt(2); volume = cube - 4 corner tetrahedra = \
         cube/3 = edge^3/(6 sqrt 2); centre of mass = vertex average = origin; each face is \
         stable (the centre projects onto the face's centroid); rotation group T, order 12."
            .into(),
    );
    Ok(shape(
        "regular_tetrahedron".into(),
        Parameters::lengths(&[("edge", e)]),
        (vertices, triangles),
        known,
    ))
}

/// A right prism over the regular `n_sides`-gon of circumradius `circumradius` (centred on the
/// `z` axis, a vertex on `+x`), spanning `0 ≤ z ≤ height`.
///
/// Known: base area `A = n/2·r²·sin(2π/n)`, volume `A·height`, centre `(0, 0, height/2)`,
/// `n + 2` stable faces, rotation group of order `2n` (the dihedral group D_n), or 24 for the
/// square prism whose height equals its side (a cube).
pub fn prism(n_sides: usize, circumradius: f64, height: f64) -> Result<Shape, ShapesError> {
    if n_sides < 3 {
        return Err(ShapesError::InvalidParameter {
            shape: "prism",
            parameter: "n_sides",
            value: n_sides as f64,
            requirement: "at least 3",
        });
    }
    let r = positive("prism", "circumradius", circumradius)?;
    let h = positive("prism", "height", height)?;
    let n = n_sides;
    let polygon = regular_polygon(n, r);
    let mesh = profile_ok(loft(&polygon, &polygon, h, Embed::Upright), "prism")?;
    let area = n as f64 / 2.0 * r * r * unit_circle(1, n).1;
    // The square prism with vertices (±r, 0), (0, ±r) has side sqrt(2 r²); at that height it is a
    // cube and gains the octahedral group.
    let is_cube = n == 4 && h == (2.0 * r * r).sqrt();
    let order = if is_cube { 24 } else { 2 * n };
    let known = derived(
        area * h,
        [0.0, 0.0, h / 2.0],
        Some(n + 2),
        Some(order),
        format!(
            "base area n/2 r^2 sin(2pi/n); volume area*height; centre of mass on the axis at \
             height/2; both caps are stable (the centre projects onto their centres) and every side \
             face is (it projects onto the midpoint of the side's mid-height line), so n+2 = {}; \
             rotation group {} of order {order}.",
            n + 2,
            if is_cube { "O (the prism is a cube)" } else { "D_n" }
        ),
    );
    let params = Parameters::default().with_integer("n_sides", n as u64);
    let params = Parameters(
        [
            params.0,
            Parameters::lengths(&[("circumradius", r), ("height", h)]).0,
        ]
        .concat(),
    );
    Ok(shape(format!("prism_{n}"), params, mesh, known))
}

/// A wedge (door stop): the right triangle with legs `run` along `x` and `rise` along `z`, its
/// right angle at the origin, extruded over `0 ≤ y ≤ width`.
///
/// Known: volume `run·rise·width/2`, centre `(run/3, width/2, rise/3)`, 5 stable faces for every
/// size, rotation group of order 1, or 2 when `run == rise`.
///
/// Derivation of the stable faces: the bottom, back and both triangular ends are stable because
/// the centre projects to `(run/3, width/2)`, `(width/2, rise/3)` and the triangle's centroid.
/// On the slope (from `(run, 0)` to `(0, rise)` in the `(x, z)` section) the foot of the
/// perpendicular from `(run/3, rise/3)` is at parameter `t = (2run² + rise²) / (3(run² + rise²))`,
/// which lies in `(1/3, 2/3)`, so the slope is stable too.
///
/// Derivation of the group: a rotation must map the two triangular ends (the only triangles) to
/// themselves. Keeping each end, it acts as a planar rotation of the right triangle, which has
/// none but the identity; swapping them (a half turn about an axis in the mid-plane) acts on the
/// triangle as a reflection, which exists only for the isosceles right triangle.
pub fn wedge(run: f64, rise: f64, width: f64) -> Result<Shape, ShapesError> {
    let a = positive("wedge", "run", run)?;
    let c = positive("wedge", "rise", rise)?;
    let w = positive("wedge", "width", width)?;
    let section = [[0.0, 0.0], [a, 0.0], [0.0, c]];
    let mesh = profile_ok(loft(&section, &section, w, Embed::SideView), "wedge")?;
    let order = if a == c { 2 } else { 1 };
    let t = (2.0 * a * a + c * c) / (3.0 * (a * a + c * c));
    let known = derived(
        a * c * w / 2.0,
        [a / 3.0, w / 2.0, c / 3.0],
        Some(5),
        Some(order),
        format!(
            "right-triangle section area run*rise/2 with centroid (run/3, rise/3); bottom, back and \
             both ends are stable; on the slope the centre projects at t = (2 run^2 + rise^2) / \
             (3 (run^2 + rise^2)) = {t} in (1/3, 2/3), so 5 stable faces; rotation group order \
             {order} (a half turn swapping the ends needs a mirror of the section, i.e. run == rise)."
        ),
    );
    Ok(shape(
        "wedge".into(),
        Parameters::lengths(&[("run", a), ("rise", c), ("width", w)]),
        mesh,
        known,
    ))
}

/// A right pyramid over the square `[−base/2, base/2]²` at `z = 0` with its apex at
/// `(0, 0, height)`.
///
/// Known: volume `base²·height/3`, centre `(0, 0, height/4)`, 5 stable faces for every
/// proportion, rotation group of order 4 (C4: the square base is the only square face).
///
/// Derivation of the stable faces: the base is stable. A triangular face is symmetric about the
/// line from the midpoint of its base edge `M = (base/2, 0, 0)` to the apex `A`, and the face's
/// normal lies in the `(x, z)` plane, so the centre projects onto the line `MA` at parameter
/// `t = (base² + height²) / (base² + 4·height²)`. That lies strictly between 1/4 and 1 for all
/// positive sizes, i.e. inside the face: the condition always holds.
pub fn square_pyramid(base: f64, height: f64) -> Result<Shape, ShapesError> {
    let s = positive("square_pyramid", "base", base)?;
    let h = positive("square_pyramid", "height", height)?;
    let half = s / 2.0;
    let square = [[-half, -half], [half, -half], [half, half], [-half, half]];
    let mesh = profile_ok(pyramid(&square, [0.0, 0.0], h), "square_pyramid")?;
    let t = (s * s + h * h) / (s * s + 4.0 * h * h);
    let known = derived(
        s * s * h / 3.0,
        [0.0, 0.0, h / 4.0],
        Some(5),
        Some(4),
        format!(
            "volume base^2 height/3; centre of mass on the axis at height/4; base stable; the centre \
             projects onto each triangle's symmetry line at t = (base^2 + height^2) / (base^2 + 4 \
             height^2) = {t} from the base edge, always in (1/4, 1), so 5 stable faces; rotation \
             group C4, order 4."
        ),
    );
    Ok(shape(
        "square_pyramid".into(),
        Parameters::lengths(&[("base", s), ("height", h)]),
        mesh,
        known,
    ))
}

/// Closed-form facts of a frustum of a regular `n`-gonal pyramid (bottom at `z = 0`, top at
/// `z = h`, both centred on the `z` axis), from the cap areas and apothems.
///
/// Volume `h/3·(A1 + √(A1A2) + A2)`; centre height
/// `zg = h·(A1 + 2√(A1A2) + 3A2) / (4·(A1 + √(A1A2) + A2))` (the standard frustum formula). Both
/// caps are stable. A side face is an isosceles trapezoid symmetric about the segment from
/// `M1 = (a1, 0)` to `M2 = (a2, h)` in the (radial, z) section, with its normal in that section,
/// so the centre projects onto that segment at `t = (h·zg − a1·(a2 − a1)) / ((a2 − a1)² + h²)`;
/// the side is stable iff `0 < t < 1`, and `t` exactly 0 or 1 is a tie (count unknown).
fn frustum_known(n: usize, areas: [f64; 2], apothems: [f64; 2], h: f64, rotation: usize) -> Known {
    let [a1, a2] = areas;
    let mid = (a1 * a2).sqrt();
    let volume = h / 3.0 * (a1 + mid + a2);
    let zg = h * (a1 + 2.0 * mid + 3.0 * a2) / (4.0 * (a1 + mid + a2));
    let [r1, r2] = apothems;
    let t = (h * zg - r1 * (r2 - r1)) / ((r2 - r1).powi(2) + h * h);
    let stable = if t > 0.0 && t < 1.0 {
        Some(n + 2)
    } else if !(0.0..=1.0).contains(&t) {
        Some(2)
    } else {
        None
    };
    derived(
        volume,
        [0.0, 0.0, zg],
        stable,
        Some(rotation),
        format!(
            "cap areas A1 (bottom), A2 (top); volume h/3 (A1 + sqrt(A1 A2) + A2); centre of mass on \
             the axis at h (A1 + 2 sqrt(A1 A2) + 3 A2) / (4 (A1 + sqrt(A1 A2) + A2)); both caps \
             stable; on each side face the centre projects onto its symmetry line (apothem a1 at \
             z=0 to a2 at z=h) at t = (h zg - a1 (a2 - a1)) / ((a2 - a1)^2 + h^2) = {t}, stable iff \
             0 < t < 1; rotation group C{n} (the caps differ), order {rotation}."
        ),
    )
}

fn frustum_params(bottom: f64, top: f64, height: f64) -> Result<(f64, f64, f64), ShapesError> {
    let b = positive("frustum", "bottom", bottom)?;
    let t = positive("frustum", "top", top)?;
    let h = positive("frustum", "height", height)?;
    if b == t {
        return Err(ShapesError::InvalidParameter {
            shape: "frustum",
            parameter: "top",
            value: t,
            requirement: "different from bottom (equal caps make a prism: use prism or box_)",
        });
    }
    Ok((b, t, h))
}

/// A frustum of a regular `n_sides`-gonal pyramid: the regular polygon of circumradius
/// `bottom_circumradius` at `z = 0` and the parallel, similarly placed one of `top_circumradius`
/// at `z = height` (a vertex of each on `+x`).
///
/// Known: the frustum formulas (see [`square_frustum`]); cap area `n/2·r²·sin(2π/n)`, apothem
/// `r·cos(π/n)`; rotation group C_n of order `n`.
pub fn frustum(
    n_sides: usize,
    bottom_circumradius: f64,
    top_circumradius: f64,
    height: f64,
) -> Result<Shape, ShapesError> {
    if n_sides < 3 {
        return Err(ShapesError::InvalidParameter {
            shape: "frustum",
            parameter: "n_sides",
            value: n_sides as f64,
            requirement: "at least 3",
        });
    }
    let (rb, rt, h) = frustum_params(bottom_circumradius, top_circumradius, height)?;
    let n = n_sides;
    let mesh = profile_ok(
        loft(
            &regular_polygon(n, rb),
            &regular_polygon(n, rt),
            h,
            Embed::Upright,
        ),
        "frustum",
    )?;
    let sin = unit_circle(1, n).1;
    let cos_half = unit_circle(1, 2 * n).0;
    let area = |r: f64| n as f64 / 2.0 * r * r * sin;
    let known = frustum_known(
        n,
        [area(rb), area(rt)],
        [rb * cos_half, rt * cos_half],
        h,
        n,
    );
    let params = Parameters::default().with_integer("n_sides", n as u64);
    let lengths = Parameters::lengths(&[
        ("bottom_circumradius", rb),
        ("top_circumradius", rt),
        ("height", h),
    ]);
    Ok(shape(
        format!("frustum_{n}"),
        Parameters([params.0, lengths.0].concat()),
        mesh,
        known,
    ))
}

/// A frustum of a square pyramid: the axis-aligned square of side `bottom` centred on the `z`
/// axis at `z = 0` and the one of side `top` at `z = height`.
///
/// Known: with `A1 = bottom²`, `A2 = top²`: volume `height/3·(A1 + √(A1A2) + A2)`, centre
/// `(0, 0, height·(A1 + 2√(A1A2) + 3A2) / (4(A1 + √(A1A2) + A2)))`; stable faces 6 or 2 by the
/// side-face condition of the section (apothems `bottom/2`, `top/2`, see the note); rotation
/// group C4 of order 4.
pub fn square_frustum(bottom: f64, top: f64, height: f64) -> Result<Shape, ShapesError> {
    let (b, t, h) = frustum_params(bottom, top, height)?;
    let square = |s: f64| {
        vec![
            [-s / 2.0, -s / 2.0],
            [s / 2.0, -s / 2.0],
            [s / 2.0, s / 2.0],
            [-s / 2.0, s / 2.0],
        ]
    };
    let mesh = profile_ok(
        loft(&square(b), &square(t), h, Embed::Upright),
        "square_frustum",
    )?;
    let known = frustum_known(4, [b * b, t * t], [b / 2.0, t / 2.0], h, 4);
    Ok(shape(
        "square_frustum".into(),
        Parameters::lengths(&[("bottom", b), ("top", t), ("height", h)]),
        mesh,
        known,
    ))
}
