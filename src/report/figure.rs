//! The pictures of the HTML report, as SVG text: plots with plotters' SVG backend (axes, ticks,
//! series), and drawings of the part (its hull seen from two sides, a resting face under the jaw,
//! the transference graph) as plotters polygons and paths on a drawing area.
//!
//! Every figure is a pure function of typed values and returns one `<svg>` element. Plotters'
//! text layout without a font backend estimates widths from the character count, which is all an
//! SVG needs (the browser sets the text), so no font files are read.

use std::f64::consts::{PI, TAU};

use nalgebra::{Point3, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::analysis::SweepInterval;
use crate::hull::{FaceId, Polyhedron};
use crate::planar::{PushReport, SqueezeReport};
use crate::replay::Pose;
use crate::transfer::TransferGraph;

/// A figure that could not be drawn, with plotters' reason.
#[derive(Debug, Clone)]
pub struct FigureError(pub String);

impl std::fmt::Display for FigureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "figure not drawn: {}", self.0)
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn err<E: std::fmt::Debug>(e: E) -> FigureError {
    FigureError(format!("{e:?}"))
}

/// Draws onto a `w × h` SVG and returns its text.
fn svg(
    w: u32,
    h: u32,
    draw: impl FnOnce(&Area) -> Result<(), FigureError>,
) -> Result<String, FigureError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw(&root)?;
        root.present().map_err(err)?;
    }
    Ok(out)
}

/// The colour of probability `p` in [0, 1]: white to a deep blue.
pub fn probability_colour(p: f64) -> RGBColor {
    let t = p.clamp(0.0, 1.0).sqrt();
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(255.0, 23.0), mix(255.0, 63.0), mix(255.0, 140.0))
}

/// The colour as CSS `rgb(…)`.
pub fn css_colour(c: RGBColor) -> String {
    format!("rgb({},{},{})", c.0, c.1, c.2)
}

const FACE_GREY: RGBColor = RGBColor(215, 215, 215);
const EDGE: RGBColor = RGBColor(60, 60, 60);
const ACCENT: RGBColor = RGBColor(200, 40, 40);
const JAW: RGBColor = RGBColor(90, 90, 90);

/// The hull seen from two opposite sides (so that every face is seen once), stable faces coloured
/// by `share` (None: grey) and labelled with their id.
pub fn hull_views(
    hull: &Polyhedron,
    share: &dyn Fn(FaceId) -> Option<f64>,
) -> Result<String, FigureError> {
    let (w, h) = (460u32, 230u32);
    svg(w, h, |root| {
        let halves = root.split_evenly((1, 2));
        let eye = Vector3::new(1.0, -1.6, 1.2).normalize();
        for (k, area) in halves.iter().enumerate() {
            let e = if k == 0 { eye } else { -eye };
            draw_hull(area, hull, &e, share)?;
            let caption = if k == 0 {
                "front, from above"
            } else {
                "back, from below"
            };
            area.draw(&Text::new(caption, (6, 4), ("sans-serif", 12).into_font()))
                .map_err(err)?;
        }
        Ok(())
    })
}

/// Hull faces beyond which only the stable faces are outlined.
const DENSE_HULL_FACES: usize = 300;

/// One orthographic view of a convex hull from direction `eye` (toward the viewer): the faces
/// facing the viewer, which for a convex solid never overlap, so no depth sort is needed.
fn draw_hull(
    area: &Area,
    hull: &Polyhedron,
    eye: &Vector3<f64>,
    share: &dyn Fn(FaceId) -> Option<f64>,
) -> Result<(), FigureError> {
    let up = Vector3::z();
    let right = up
        .cross(eye)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x);
    let screen_up = eye.cross(&right);
    let project = |p: &Point3<f64>| (p.coords.dot(&right), p.coords.dot(&screen_up));
    let pts: Vec<(f64, f64)> = hull.vertices.iter().map(project).collect();
    let (w, h) = area.dim_in_pixel();
    let (x0, x1, y0, y1) = bounds(&pts);
    let scale =
        ((w as f64 - 20.0) / (x1 - x0).max(1e-12)).min((h as f64 - 30.0) / (y1 - y0).max(1e-12));
    let to_px = |(x, y): (f64, f64)| {
        let cx = (x0 + x1) / 2.0;
        let cy = (y0 + y1) / 2.0;
        (
            (w as f64 / 2.0 + (x - cx) * scale).round() as i32,
            (h as f64 / 2.0 + 8.0 - (y - cy) * scale).round() as i32,
        )
    };
    let dense_faces = (hull.faces.len() > DENSE_HULL_FACES).then_some(hull.faces.len());
    for face in &hull.faces {
        if face.normal.dot(eye) <= 1e-9 {
            continue;
        }
        let poly: Vec<(i32, i32)> = face.vertices.iter().map(|&v| to_px(pts[v.0])).collect();
        let fill = share(face.id).map_or(FACE_GREY, probability_colour);
        area.draw(&Polygon::new(poly.clone(), fill.filled()))
            .map_err(err)?;
        // A dense hull (a scan, a fine tessellation) is drawn without the outlines of its other
        // faces: at this size they would be a grey smear, and each is an SVG element.
        if dense_faces.is_none() || share(face.id).is_some() {
            let mut outline = poly.clone();
            outline.push(poly[0]);
            area.draw(&PathElement::new(outline, EDGE.stroke_width(1)))
                .map_err(err)?;
        }
        if share(face.id).is_some() {
            let n = poly.len() as f64;
            let cx = poly.iter().map(|p| p.0 as f64).sum::<f64>() / n;
            let cy = poly.iter().map(|p| p.1 as f64).sum::<f64>() / n;
            let label = format!("F{}", face.id.0);
            area.draw(&Text::new(
                label,
                (cx as i32 - 8, cy as i32 - 6),
                ("sans-serif", 11).into_font().color(&BLACK),
            ))
            .map_err(err)?;
        }
    }
    Ok(())
}

fn bounds(pts: &[(f64, f64)]) -> (f64, f64, f64, f64) {
    pts.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), &(x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
    )
}

/// h(θ) = max_p p·(cos θ, sin θ): the support (radius) function of `polygon` about its origin.
fn support(polygon: &[[f64; 2]], theta: f64) -> f64 {
    let (s, c) = theta.sin_cos();
    polygon
        .iter()
        .map(|p| p[0] * c + p[1] * s)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// `[lo, hi]` (radians, hi > lo, lo within one period) as degree intervals inside [0, period).
fn wrapped_degrees(lo: f64, hi: f64, period: f64) -> Vec<(f64, f64)> {
    let lo = lo.rem_euclid(period);
    let hi = lo + (hi - lo).max(0.0);
    let d = |x: f64| x.to_degrees();
    if hi <= period {
        vec![(d(lo), d(hi))]
    } else {
        vec![(d(lo), d(period)), (0.0, d(hi - period))]
    }
}

const BASIN: [RGBColor; 2] = [RGBColor(205, 222, 245), RGBColor(240, 225, 200)];

/// A function of an angle in degrees over [0, period) with its basins shaded and the stable
/// angles marked.
fn angle_plot(
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    period: f64,
    f: &dyn Fn(f64) -> f64,
    basins: &[[f64; 2]],
    stable: &[f64],
) -> Result<String, FigureError> {
    // 360 samples: one per degree of a push's period, two per degree of a squeeze's, finer than
    // the figure's pixels, so the kinks at edge normals stay visible.
    let n = 360;
    let series: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let t = period * i as f64 / n as f64;
            (t.to_degrees(), f(t))
        })
        .collect();
    let lo = series.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = series.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let pad = ((hi - lo) * 0.08).max(hi.abs() * 1e-3).max(1e-9);
    let (y0, y1) = (lo - pad, hi + pad);
    let x1 = period.to_degrees();
    svg(300, 190, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(caption, ("sans-serif", 13))
            .margin(6)
            .x_label_area_size(30)
            .y_label_area_size(46)
            .build_cartesian_2d(0f64..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(5)
            .y_labels(4)
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 10))
            .draw()
            .map_err(err)?;
        for (i, b) in basins.iter().enumerate() {
            for (a, z) in wrapped_degrees(b[0], b[1], period) {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, y0), (z, y1)],
                        BASIN[i % 2].filled(),
                    )))
                    .map_err(err)?;
            }
        }
        chart
            .draw_series(LineSeries::new(series, BLUE.stroke_width(2)))
            .map_err(err)?;
        chart
            .draw_series(stable.iter().map(|&s| {
                let x = s.rem_euclid(period).to_degrees();
                Circle::new((x, f(s)), 3, ACCENT.filled())
            }))
            .map_err(err)?;
        Ok(())
    })
}

/// The radius function of a resting face's polygon against the jaw angle ψ (the jaw touches
/// where the support in direction ψ + π is), the push basins shaded, each stable edge's flush
/// angle marked.
pub fn push_plot(
    face: FaceId,
    polygon: &[[f64; 2]],
    push: &PushReport,
    flush: &[f64],
) -> Result<String, FigureError> {
    angle_plot(
        &format!("F{} push: radius function", face.0),
        "jaw angle ψ (°)",
        "radius",
        TAU,
        &|psi| support(polygon, psi + PI),
        &push.basins,
        flush,
    )
}

/// The diameter (width) function of a resting face's polygon over [0°, 180°), the squeeze basins
/// shaded and the stable orientations marked.
pub fn squeeze_plot(
    face: FaceId,
    polygon: &[[f64; 2]],
    squeeze: &SqueezeReport,
) -> Result<String, FigureError> {
    angle_plot(
        &format!("F{} squeeze: diameter function", face.0),
        "jaw orientation θ (°)",
        "width",
        PI,
        &|t| support(polygon, t) + support(polygon, t + PI),
        &squeeze.basins,
        &squeeze.stable_orientations,
    )
}

/// The α_T sweep as a strip over [0°, 360°): intervals satisfying the Theorem green, one-loop
/// intervals without a unique largest θ amber, others grey, undefined ones hatched dark; the
/// chosen α_T marked.
pub fn alpha_t_strip(sweep: &[SweepInterval], chosen: Option<f64>) -> Result<String, FigureError> {
    svg(620, 70, |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(6)
            .x_label_area_size(24)
            .build_cartesian_2d(0f64..360f64, 0f64..1f64)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_y_axis()
            .x_labels(13)
            .x_desc("α_T (°)")
            .label_style(("sans-serif", 10))
            .draw()
            .map_err(err)?;
        for iv in sweep {
            let colour = if iv.satisfies {
                RGBColor(80, 170, 90)
            } else if iv.undefined {
                RGBColor(70, 70, 70)
            } else if iv.loops == 1 {
                RGBColor(230, 180, 60)
            } else {
                RGBColor(200, 200, 200)
            };
            for (a, z) in wrapped_degrees(iv.interval[0], iv.interval[1], TAU) {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, 0.0), (z, 1.0)],
                        colour.filled(),
                    )))
                    .map_err(err)?;
            }
        }
        if let Some(a) = chosen {
            let x = a.rem_euclid(TAU).to_degrees();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x, 0.0), (x, 1.0)],
                    BLACK.stroke_width(3),
                )))
                .map_err(err)?;
        }
        Ok(())
    })
}

/// G_S(α_T) drawn: faces on a circle (coloured by `share`), one arrow per arc labelled with its θ
/// in degrees; arcs of a loop red, unreachable arcs dashed grey.
pub fn graph_drawing(
    graph: &TransferGraph,
    share: &dyn Fn(FaceId) -> Option<f64>,
) -> Result<String, FigureError> {
    let mut faces: Vec<FaceId> = graph.arcs.iter().flat_map(|a| [a.from, a.to]).collect();
    faces.sort_unstable();
    faces.dedup();
    let (w, h) = (360u32, 320u32);
    let n = faces.len().max(1) as f64;
    let r = 120.0;
    let centre = (w as f64 / 2.0, h as f64 / 2.0 + 6.0);
    let at = |f: FaceId| {
        let i = faces.iter().position(|&g| g == f).unwrap_or(0) as f64;
        let a = -PI / 2.0 + TAU * i / n;
        (centre.0 + r * a.cos(), centre.1 + r * a.sin())
    };
    let in_loop = |from: FaceId, to: FaceId| {
        graph.loops.iter().any(|l| {
            l.iter()
                .enumerate()
                .any(|(i, &f)| f == from && l[(i + 1) % l.len()] == to)
        })
    };
    svg(w, h, |root| {
        let node_r = 17.0;
        for arc in &graph.arcs {
            let (a, b) = (at(arc.from), at(arc.to));
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = (dx * dx + dy * dy).sqrt().max(1e-9);
            let (ux, uy) = (dx / len, dy / len);
            // A small sideways offset keeps the two arcs of a 2-loop apart.
            let (ox, oy) = (-uy * 5.0, ux * 5.0);
            let start = (a.0 + ux * node_r + ox, a.1 + uy * node_r + oy);
            let end = (b.0 - ux * node_r + ox, b.1 - uy * node_r + oy);
            let colour = if in_loop(arc.from, arc.to) {
                ACCENT
            } else if arc.reachable {
                EDGE
            } else {
                RGBColor(170, 170, 170)
            };
            let px = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
            root.draw(&PathElement::new(
                vec![px(start), px(end)],
                colour.stroke_width(2),
            ))
            .map_err(err)?;
            let head = [
                px(end),
                px((end.0 - ux * 9.0 - uy * 4.5, end.1 - uy * 9.0 + ux * 4.5)),
                px((end.0 - ux * 9.0 + uy * 4.5, end.1 - uy * 9.0 - ux * 4.5)),
            ];
            root.draw(&Polygon::new(head.to_vec(), colour.filled()))
                .map_err(err)?;
            let mid = (
                (start.0 + end.0) / 2.0 + ox * 2.0,
                (start.1 + end.1) / 2.0 + oy * 2.0,
            );
            let label = format!(
                "{:.1}°{}",
                arc.theta.to_degrees(),
                if arc.reachable { "" } else { " (beyond)" }
            );
            root.draw(&Text::new(
                label,
                px((mid.0 - 14.0, mid.1 - 6.0)),
                ("sans-serif", 10).into_font().color(&colour),
            ))
            .map_err(err)?;
        }
        for &f in &faces {
            let c = at(f);
            let fill = share(f).map_or(FACE_GREY, probability_colour);
            let p = (c.0.round() as i32, c.1.round() as i32);
            root.draw(&Circle::new(p, node_r as i32, fill.filled()))
                .map_err(err)?;
            root.draw(&Circle::new(p, node_r as i32, EDGE.stroke_width(1)))
                .map_err(err)?;
            root.draw(&Text::new(
                format!("F{}", f.0),
                (p.0 - 9, p.1 - 6),
                ("sans-serif", 11).into_font().color(&BLACK),
            ))
            .map_err(err)?;
        }
        Ok(())
    })
}

/// One picture of a storyboard: the part's resting face seen from above in the jaw's frame (the
/// jaw at the bottom pushing up), the edge flush with the jaw red; `before`, when given, is the
/// face before the step, turned with the jaw, dashed.
pub fn step_picture(
    polygon: &[[f64; 2]],
    pose: &Pose,
    before: Option<(&[[f64; 2]], f64)>,
    caption: &str,
) -> Result<String, FigureError> {
    // The jaw pushes in direction `jaw` (table frame): turn it to +y.
    let to_jaw = |p: &[f64; 2], jaw: f64| {
        let a = PI / 2.0 - jaw;
        let (s, c) = a.sin_cos();
        (p[0] * c - p[1] * s, p[0] * s + p[1] * c)
    };
    let now: Vec<(f64, f64)> = polygon.iter().map(|p| to_jaw(p, pose.jaw)).collect();
    let old: Vec<(f64, f64)> = before
        .map(|(poly, jaw)| poly.iter().map(|p| to_jaw(p, jaw)).collect())
        .unwrap_or_default();
    let all: Vec<(f64, f64)> = now.iter().chain(&old).copied().collect();
    let (x0, x1, _, _) = bounds(&all);
    let jaw_y = now.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let y1 = all.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let y0 = jaw_y.min(all.iter().map(|p| p.1).fold(f64::INFINITY, f64::min));
    let (w, h) = (170u32, 170u32);
    svg(w, h, |root| {
        let scale = (140.0 / (x1 - x0).max(1e-12)).min(110.0 / (y1 - y0).max(1e-12));
        let cx = (x0 + x1) / 2.0;
        let px = |(x, y): (f64, f64)| {
            (
                (w as f64 / 2.0 + (x - cx) * scale).round() as i32,
                (150.0 - (y - y0) * scale).round() as i32,
            )
        };
        root.draw(&Text::new(
            caption.to_string(),
            (4, 2),
            ("sans-serif", 11).into_font(),
        ))
        .map_err(err)?;
        if !old.is_empty() {
            let mut o: Vec<(i32, i32)> = old.iter().map(|&p| px(p)).collect();
            o.push(o[0]);
            for dash in o.windows(2).flat_map(|s| dashes(s[0], s[1])) {
                root.draw(&PathElement::new(
                    dash.to_vec(),
                    RGBColor(120, 120, 120).stroke_width(1),
                ))
                .map_err(err)?;
            }
        }
        let poly: Vec<(i32, i32)> = now.iter().map(|&p| px(p)).collect();
        root.draw(&Polygon::new(
            poly.clone(),
            RGBColor(205, 222, 245).filled(),
        ))
        .map_err(err)?;
        let mut outline = poly.clone();
        outline.push(poly[0]);
        root.draw(&PathElement::new(outline, EDGE.stroke_width(1)))
            .map_err(err)?;
        if let Some(e) = pose.edge.map(|e| e.0).filter(|&e| e < poly.len()) {
            root.draw(&PathElement::new(
                vec![poly[e], poly[(e + 1) % poly.len()]],
                ACCENT.stroke_width(3),
            ))
            .map_err(err)?;
        }
        let com = px((0.0, 0.0));
        root.draw(&Cross::new(com, 4, BLACK.stroke_width(1)))
            .map_err(err)?;
        let jy = px((0.0, jaw_y)).1 + 3;
        root.draw(&Rectangle::new(
            [(12, jy), (w as i32 - 12, jy + 6)],
            JAW.filled(),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            "jaw ↑".to_string(),
            (w as i32 / 2 - 12, jy + 6),
            ("sans-serif", 10).into_font(),
        ))
        .map_err(err)?;
        Ok(())
    })
}

/// The dashes of segment a–b: pieces 4 px long with 4 px gaps.
fn dashes(a: (i32, i32), b: (i32, i32)) -> Vec<[(i32, i32); 2]> {
    let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
    let len = (dx * dx + dy * dy).sqrt();
    let n = (len / 4.0).ceil().max(1.0) as usize;
    let at = |i: usize| {
        let t = (i as f64 / n as f64).min(1.0);
        (
            (a.0 as f64 + dx * t).round() as i32,
            (a.1 as f64 + dy * t).round() as i32,
        )
    };
    (0..n).step_by(2).map(|i| [at(i), at(i + 1)]).collect()
}

/// A histogram of `values` in `bins` equal bins over their range (one bin per value when they
/// are integers spanning fewer than 30), with `x_desc` below.
pub fn histogram(values: &[f64], bins: usize, x_desc: &str) -> Result<String, FigureError> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let integers = !finite.is_empty() && finite.iter().all(|v| v.fract() == 0.0);
    let (lo, hi, bins) = if finite.is_empty() {
        (0.0, 1.0, bins)
    } else if integers && hi - lo < 30.0 {
        // One bin per integer, centred on it.
        (lo - 0.5, hi + 0.5, (hi - lo) as usize + 1)
    } else if hi - lo < 1e-12 {
        (lo - 0.5, hi + 0.5, bins)
    } else {
        (lo, hi, bins)
    };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u32; bins];
    for v in &finite {
        let i = (((v - lo) / width).floor() as usize).min(bins - 1);
        counts[i] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1);
    svg(360, 200, |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(36)
            .build_cartesian_2d(lo..hi, 0u32..top + 1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_desc)
            .y_desc("parts")
            .label_style(("sans-serif", 10))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(counts.iter().enumerate().map(|(i, &c)| {
                let a = lo + width * i as f64;
                Rectangle::new([(a, 0), (a + width, c)], RGBColor(70, 110, 170).filled())
            }))
            .map_err(err)?;
        Ok(())
    })
}

/// Stacked horizontal bars, one per design: the unique share dark, the up-to-symmetry share light
/// after it, on a 0–100 % axis.
pub fn design_bars(bars: &[(String, f64, f64)]) -> Result<String, FigureError> {
    let n = bars.len().max(1);
    let h = 40 + 26 * n as u32;
    svg(560, h, |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(4)
            .build_cartesian_2d(0f64..100f64, 0f64..n as f64)
            .map_err(err)?;
        // The design names are written beside their bars, so the y axis has no labels.
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_y_axis()
            .x_desc("parts oriented (%)")
            .label_style(("sans-serif", 10))
            .draw()
            .map_err(err)?;
        for (i, (_, unique, sym)) in bars.iter().enumerate() {
            let y0 = n as f64 - i as f64 - 0.85;
            let y1 = n as f64 - i as f64 - 0.15;
            let u = 100.0 * unique;
            let s = 100.0 * sym;
            chart
                .draw_series([
                    Rectangle::new([(0.0, y0), (u, y1)], RGBColor(40, 80, 150).filled()),
                    Rectangle::new([(u, y0), (u + s, y1)], RGBColor(150, 180, 225).filled()),
                ])
                .map_err(err)?;
            let name = &bars[i].0;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{name}: {:.0} %", u + s),
                    ((u + s + 1.0).min(80.0), (y0 + y1) / 2.0 + 0.15),
                    ("sans-serif", 10).into_font(),
                )))
                .map_err(err)?;
        }
        Ok(())
    })
}
