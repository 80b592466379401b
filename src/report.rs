//! Human-readable views of the analysis documents. Every number shown here is a field of the
//! JSON document ([`crate::analysis::Analysis`]); nothing is computed for display only except unit
//! conversions (radians → degrees).

use std::fmt::Write;

use crate::analysis::Analysis;
use crate::planar::render_tables;

fn yes_no(b: bool) -> &'static str {
    if b {
        "holds"
    } else {
        "fails"
    }
}

/// The `analyze` summary: part, mass, hull and the stable-pose table.
pub fn render_analysis(a: &Analysis) -> String {
    let mut s = String::new();
    let units = a.part.units.name();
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
        let prob = |x: Option<f64>| x.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into());
        let _ = writeln!(
            s,
            "{:>5}  ({:>7.4}, {:>7.4}, {:>7.4})  {:>10}  {:>10}  {:>10.4}  {:>8.4}  {:>5.1}  {}",
            p.face.0,
            p.normal[0],
            p.normal[1],
            p.normal[2],
            prob(p.probability.solid_angle),
            prob(p.probability.gauss_map),
            p.com_height,
            p.stability_margin,
            p.min_tip_angle.to_degrees(),
            if p.marginal { "MARGINAL" } else { "" }
        );
    }
    if let Some(l) = &a.lemma {
        let _ = writeln!(
            s,
            "\nLemma: condition (a) {}, condition (b) {}; Orientation-fixed Strategy: {} pushes, {}",
            yes_no(l.condition_a),
            yes_no(l.condition_b),
            l.strategy.pushes.len(),
            if l.strategy.verified { "verified by simulation" } else { "NOT verified by simulation" }
        );
        if let Some(d) = &l.strategy.disagreement {
            let _ = writeln!(s, "  Lemma and simulation disagree: {d}");
        }
        s.push_str(&render_tables(l, &|f| format!("F{f}"), &|v| {
            format!("v{v}")
        }));
    }
    if let Some(t) = &a.theorem {
        let _ = writeln!(
            s,
            "\nTheorem: {} ({} α_T intervals swept, {} satisfy it)",
            if t.holds { "holds" } else { "does not hold" },
            t.sweep_intervals,
            t.alpha_t_intervals.len()
        );
        if let Some(f) = &t.failed_condition {
            let _ = writeln!(
                s,
                "  failed: {}",
                serde_json::to_string(f).unwrap_or_default()
            );
        }
        if let (Some(at), Some(lp), Some(ff)) = (t.alpha_t, &t.r#loop, t.final_face) {
            let faces: Vec<String> = lp.iter().map(|f| f.0.to_string()).collect();
            let _ = writeln!(
                s,
                "  α_T = {:.4} rad ({:.2}°), loop {{{}}}, final face {}",
                at,
                at.to_degrees(),
                faces.join(", "),
                ff.0
            );
        }
        if let Some(p) = &t.paper_plan {
            let _ = writeln!(
                s,
                "  paper plan: {} tilts, {} pushes, {}",
                p.tilts,
                p.pushes,
                if p.verified {
                    "verified by simulation"
                } else {
                    "NOT verified"
                }
            );
        }
    }
    for w in &a.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}
