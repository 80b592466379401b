//! `sensorless plan2d`: Goldberg's shortest push and squeeze plans for one convex polygon.

use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use nalgebra::Point2;
use serde::Serialize;

use sensorless::analysis::ErrorDocument;
use sensorless::planar::{plan_push_2d, plan_squeeze_2d, Plan};
use sensorless::Tolerances;

use super::args::Plan2dArgs;

#[derive(Serialize)]
struct Plan2dDocument {
    schema_version: u32,
    polygon: Vec<[f64; 2]>,
    center: [f64; 2],
    push: Plan,
    squeeze: Plan,
}

/// Exit 1 with an error document (kind `polygon`) for a polygon file that cannot be read or
/// planned, as the part commands do for a rejected part.
pub fn run(a: &Plan2dArgs) -> Result<ExitCode> {
    let doc = match document(a) {
        Ok(doc) => doc,
        Err(e) => {
            let message = format!("{e:#}");
            if a.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&ErrorDocument::of_kind(
                        &a.polygon, "polygon", &message
                    ))?
                );
            }
            eprintln!("rejected: {message}");
            return Ok(ExitCode::from(1));
        }
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        for (name, p) in [("push", &doc.push), ("squeeze", &doc.squeeze)] {
            let steps: Vec<String> = p
                .alphas
                .iter()
                .map(|x| format!("{:.2}°", x.to_degrees()))
                .collect();
            // The status as JSON names it (`found`, …), not as Rust does.
            let status = serde_json::to_value(p.status)?;
            println!(
                "{name:<8} {}: {} actions, symmetry {}, relative jaw rotations [{}] (degrees, \
                 counter-clockwise seen from above)",
                status.as_str().unwrap_or("?"),
                p.alphas.len(),
                p.symmetry,
                steps.join(", ")
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The polygon file read and planned.
fn document(a: &Plan2dArgs) -> Result<Plan2dDocument> {
    let text = std::fs::read_to_string(&a.polygon)
        .with_context(|| format!("reading {}", a.polygon.display()))?;
    let mut pts = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let nums: Vec<f64> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| t.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}: line {}: expected `x y`", a.polygon.display(), i + 1))?;
        if nums.len() != 2 || !nums.iter().all(|x| x.is_finite()) {
            bail!(
                "{}: line {}: expected two finite numbers `x y`",
                a.polygon.display(),
                i + 1
            );
        }
        pts.push(Point2::new(nums[0], nums[1]));
    }
    let center = match &a.center {
        Some(c) => {
            let v: Vec<f64> = c
                .split(',')
                .map(|t| t.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .context("--center takes X,Y")?;
            if v.len() != 2 {
                bail!("--center takes X,Y");
            }
            Point2::new(v[0], v[1])
        }
        None => area_centroid(&pts)
            .with_context(|| format!("{}: the polygon has no area", a.polygon.display()))?,
    };
    let local: Vec<Point2<f64>> = pts.iter().map(|p| Point2::from(p - center)).collect();
    let tol = Tolerances::default();
    let push = plan_push_2d(&local, &tol).with_context(|| a.polygon.display().to_string())?;
    let squeeze = plan_squeeze_2d(&local, &tol).with_context(|| a.polygon.display().to_string())?;
    Ok(Plan2dDocument {
        schema_version: sensorless::analysis::SCHEMA_VERSION,
        polygon: pts.iter().map(|p| [p.x, p.y]).collect(),
        center: [center.x, center.y],
        push,
        squeeze,
    })
}

/// Area centroid of a simple polygon given counter-clockwise or clockwise.
fn area_centroid(p: &[Point2<f64>]) -> Option<Point2<f64>> {
    let n = p.len();
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (u, v) = (p[i], p[(i + 1) % n]);
        let c = u.x * v.y - v.x * u.y;
        a += c;
        cx += (u.x + v.x) * c;
        cy += (u.y + v.y) * c;
    }
    (a.abs() > 0.0).then(|| Point2::new(cx / (3.0 * a), cy / (3.0 * a)))
}
