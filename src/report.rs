//! Human-readable views of the analysis documents. Every number shown here is a field of the
//! JSON document ([`crate::analysis::Analysis`]); nothing is computed for display only except unit
//! conversions (radians → degrees).

use std::fmt::Write;

use crate::analysis::Analysis;

/// The `analyze` summary: part, mass, hull and the stable-pose table.
pub fn render_analysis(a: &Analysis) -> String {
    let mut s = String::new();
    let units = match serde_json::to_value(a.part.units) {
        Ok(serde_json::Value::String(u)) => u,
        _ => String::from("?"),
    };
    let _ = writeln!(s, "part      {}", a.part.path);
    let _ = writeln!(
        s,
        "mesh      {} vertices, {} triangles, {} shell(s), units: {}",
        a.part.n_vertices, a.part.n_triangles, a.part.shells, units
    );
    let c = a.mass.center_of_mass;
    let _ = writeln!(
        s,
        "mass      volume {:.6}, centre of mass ({:.6}, {:.6}, {:.6}) [{}]",
        a.mass.volume, c[0], c[1], c[2], a.mass.com_source
    );
    let pm = a.mass.principal_moments;
    let _ = writeln!(
        s,
        "inertia   principal moments {:.6e} {:.6e} {:.6e} (unit density)",
        pm[0], pm[1], pm[2]
    );
    let _ = writeln!(
        s,
        "hull      {} vertices, {} faces (from {} triangles)",
        a.hull.n_vertices, a.hull.n_faces, a.hull.n_triangles
    );
    let _ = writeln!(s, "\nstable poses: {}", a.stable_poses.len());
    let _ = writeln!(
        s,
        "{:>5}  {:>26}  {:>10}  {:>10}  {:>10}  {:>8}  {:>5}  note",
        "face", "normal", "P(solid)", "P(gauss)", "COM h", "margin", "tip°"
    );
    for p in &a.stable_poses {
        let prob = |key: &str| {
            p.probability
                .as_ref()
                .and_then(|v| v.get(key))
                .and_then(|v| v.as_f64())
                .map(|x| format!("{x:.4}"))
                .unwrap_or_else(|| "-".into())
        };
        let _ = writeln!(
            s,
            "{:>5}  ({:>7.4}, {:>7.4}, {:>7.4})  {:>10}  {:>10}  {:>10.4}  {:>8.4}  {:>5.1}  {}",
            p.face.0,
            p.normal[0],
            p.normal[1],
            p.normal[2],
            prob("solid_angle"),
            prob("gauss_map"),
            p.com_height,
            p.stability_margin,
            p.min_tip_angle.to_degrees(),
            if p.marginal { "MARGINAL" } else { "" }
        );
    }
    for w in &a.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}
