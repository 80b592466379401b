//! The part report: one part's review, section by section, from its [`ReviewDocument`].

use std::fmt::Write;

use crate::analysis::{
    analyze_until, review_document, Analysis, AnalyzeOptions, PlanDocument, PlanMargin, PoseInfo,
    ReviewDocument, StoryKind, Storyboard,
};
use crate::batch::{Analyzed, Analyzer, RowError};
use crate::hull::{FaceId, Polyhedron};
use crate::part::Part;
use crate::plan::{Change, NearbyDevice};
use crate::plan::{DeadPair, PairState};
use crate::plan::{PlanStatus, StepKind};
use crate::planar::edge_normal;
use crate::report::figure;
use nalgebra::Point2;

use super::{deg, escape, face, fig, holds, int, name, num, opt, opt_small, page, shown, small};

/// The part report of `doc`, with `hull` the part's hull at its tolerance (the faces the
/// analysis numbers).
pub fn part_report(doc: &ReviewDocument, hull: &Polyhedron) -> String {
    let a = &doc.analysis;
    let mut b = String::new();
    let _ = writeln!(
        b,
        "<h1>Sensorless orienting review: {}</h1>",
        escape(&a.part.path)
    );
    b.push_str(&verdict(a));
    b.push_str(&provenance(doc));
    b.push_str(&poses(a, hull));
    b.push_str(&mechanics(a));
    b.push_str(&paper(doc));
    b.push_str(&plan(doc));
    b.push_str(&robustness(a));
    if !a.warnings.is_empty() {
        b.push_str("<h2>Warnings</h2><ul>");
        for w in &a.warnings {
            let _ = write!(b, "<li>{}</li>", escape(w));
        }
        b.push_str("</ul>");
    }
    page(&format!("sensorless: {}", a.part.path), &b, false)
}

fn verdict(a: &Analysis) -> String {
    let mut s = String::from("<p class=\"verdict\">");
    match &a.plan {
        Some(p) => {
            let r = &p.result;
            match (r.status, r.length) {
                (PlanStatus::Found, Some(l)) => {
                    let _ = write!(
                        s,
                        "<span class=\"good\">Orientable</span>: a plan of {} steps{} puts the part \
                         into one pose{} (status <code>{}</code>, goal <code>{}</code>, replay \
                         verified: {}).",
                        int("/analysis/plan/length", l),
                        if r.shortest { ", the shortest," } else { " (not proven shortest)" },
                        if name(&r.goal) == "unique" { "" } else { " up to the part's symmetry" },
                        name(&r.status),
                        name(&r.goal),
                        if r.verified { "yes" } else { "<span class=\"bad\">no</span>" }
                    );
                }
                _ => {
                    let _ = write!(
                        s,
                        "<span class=\"bad\">No plan</span> (status <code>{}</code>): {}",
                        name(&r.status),
                        escape(r.reason.as_deref().unwrap_or("no reason given"))
                    );
                }
            }
        }
        None => s.push_str(
            "<span class=\"bad\">The planner could not model this part</span> (see the warnings).",
        ),
    }
    if let Some(st) = &a.stability {
        let _ = write!(
            s,
            " Verdict stability: {} of {} perturbed copies agree{}.",
            int("/analysis/stability/agree", st.agree),
            int("/analysis/stability/copies", st.copies),
            if st.fragile {
                " — <span class=\"bad\">fragile</span>: the verdict flips within the tolerances"
            } else {
                ""
            }
        );
    }
    s.push_str("</p>\n");
    s
}

fn provenance(doc: &ReviewDocument) -> String {
    let mut s = String::from("<h2>What was analysed</h2>\n<table>\n");
    let rows = [source_rows(doc), tolerance_rows(doc), option_rows(doc)];
    for (k, v) in rows.iter().flatten() {
        let _ = writeln!(
            s,
            "<tr><th class=\"l\">{k}</th><td class=\"l\">{v}</td></tr>"
        );
    }
    s.push_str("</table>\n");
    s
}

/// The provenance rows of the file, mesh, mass and hull.
fn source_rows(doc: &ReviewDocument) -> Vec<(&'static str, String)> {
    let a = &doc.analysis;
    let units = a.part.units.name();
    let mut rows = Vec::new();
    rows.push(("file", escape(&doc.source.path)));
    rows.push((
        "SHA-256",
        doc.source
            .sha256
            .as_deref()
            .map_or("not readable".into(), |h| format!("<code>{h}</code>")),
    ));
    rows.push((
        "size",
        doc.source.bytes.map_or("—".into(), |n| {
            format!("{} bytes", int("/source/bytes", n as usize))
        }),
    ));
    rows.push((
        "mesh",
        format!(
            "{} vertices, {} triangles, {} shell(s); units: {}",
            int("/analysis/part/n_vertices", a.part.n_vertices),
            int("/analysis/part/n_triangles", a.part.n_triangles),
            int("/analysis/part/shells", a.part.shells),
            escape(units)
        ),
    ));
    let c = a.mass.center_of_mass;
    rows.push((
        "mass",
        format!(
            "volume {}, centre of mass ({}, {}, {}) [{}]",
            num("/analysis/mass/volume", a.mass.volume, 4),
            num("/analysis/mass/center_of_mass/0", c[0], 4),
            num("/analysis/mass/center_of_mass/1", c[1], 4),
            num("/analysis/mass/center_of_mass/2", c[2], 4),
            a.mass.com_source
        ),
    ));
    rows.push((
        "hull",
        format!(
            "{} vertices, {} faces at the part tolerance ({} as drawn; {} merged); diagonal {}",
            int("/analysis/hull/n_vertices", a.hull.n_vertices),
            int("/analysis/hull/n_faces", a.hull.n_faces),
            int("/analysis/hull/n_drawn_faces", a.hull.n_drawn_faces),
            a.hull.merged.len(),
            num("/analysis/hull/diagonal", a.hull.diagonal, 4)
        ),
    ));
    if let Some(t) = &a.hull.thinned {
        rows.push((
            "dense mesh",
            format!(
                "the hull is that of {} of its {} vertices, every vertex within {} {units} of it (limit {} {units}, a quarter of the part tolerance)",
                int("/analysis/hull/thinned/kept", t.kept),
                int("/analysis/hull/thinned/points", t.points),
                small("/analysis/hull/thinned/distance", t.distance, 4),
                small("/analysis/hull/thinned/limit", t.limit, 4),
            ),
        ));
    }
    rows
}

/// The provenance rows of the physical and numerical tolerances and the device.
fn tolerance_rows(doc: &ReviewDocument) -> Vec<(&'static str, String)> {
    let t = &doc.analysis.tolerances;
    let d = &t.device;
    let units = doc.analysis.part.units.name();
    let mut rows = Vec::new();
    rows.push((
        "part tolerance",
        format!(
            "surface ±{} {units}, centre of mass within {} {units} (physical: what a real part may differ by)",
            small("/analysis/tolerances/part/surface", t.part.surface, 4),
            small("/analysis/tolerances/part/com", t.part.com, 4),
        ),
    ));
    rows.push((
        "device",
        format!(
            "jaw turns ±{}°, tilts ±{}° up to {}° ({} tilt), jaw friction {}, table friction {}, landings after a tilt turned by up to {}°",
            deg(
                "/analysis/tolerances/device/jaw_accuracy",
                d.jaw_accuracy,
                3
            ),
            deg(
                "/analysis/tolerances/device/tilt_accuracy",
                d.tilt_accuracy,
                3
            ),
            deg("/analysis/tolerances/device/max_tilt", d.max_tilt, 1),
            name(&d.tilt_model),
            num(
                "/analysis/tolerances/device/jaw_friction",
                d.jaw_friction,
                3
            ),
            num(
                "/analysis/tolerances/device/table_friction",
                d.table_friction,
                3
            ),
            deg(
                "/analysis/tolerances/device/release_yaw",
                d.release_yaw,
                3
            ),
        ),
    ));
    rows.push((
        "numerical tolerances",
        format!(
            "coplanar distance {} of the diagonal, angles {} rad (these only break floating-point ties)",
            small("/analysis/tolerances/numerical/coplanar_distance", t.numerical.coplanar_distance, 8),
            small("/analysis/tolerances/numerical/angle", t.numerical.angle, 8),
        ),
    ));
    rows
}

/// The provenance rows of the options and the tool.
fn option_rows(doc: &ReviewDocument) -> Vec<(&'static str, String)> {
    let mut rows = Vec::new();
    let o = &doc.options;
    rows.push((
        "options",
        format!(
            "plan budget {} beliefs, {} state transitions, {} s; margin Monte Carlo {} draws; \
             {} perturbed copies for the verdict stability{}{}",
            int("/options/plan/budget_beliefs", o.plan.budget_beliefs),
            o.plan.budget_work.map_or("unlimited".into(), |w| int(
                "/options/plan/budget_work",
                w as usize
            )),
            num("/options/plan/budget_seconds", o.plan.budget_seconds, 0),
            o.margin
                .as_ref()
                .map_or("no".into(), |m| int("/options/margin/draws", m.draws)),
            int("/options/stability_copies", o.stability_copies),
            o.drops.map_or(String::new(), |n| format!(
                "; {} simulated drops",
                int("/options/drops", n)
            )),
            o.simulate.map_or(String::new(), |n| format!(
                "; {} simulated plan runs",
                int("/options/simulate", n)
            )),
        ),
    ));
    rows.push((
        "tool",
        format!("{} {}", doc.tool.name, escape(doc.tool.version)),
    ));
    rows
}

/// The probability colour scale.
fn legend() -> String {
    let mut s = String::from("<p class=\"note\">Probability: ");
    for p in [0.0, 0.05, 0.1, 0.25, 0.5, 1.0] {
        let _ = write!(
            s,
            "<span class=\"swatch\" style=\"background: {}\"></span> {p} ",
            figure::css_colour(figure::probability_colour(p))
        );
    }
    s.push_str("</p>");
    s
}

/// The estimators whose per-face probabilities exist, with their name and field.
fn estimators(a: &Analysis) -> Vec<(&'static str, &'static str)> {
    let mut out = Vec::new();
    let any = |f: &dyn Fn(&PoseInfo) -> Option<f64>| a.stable_poses.iter().any(|p| f(p).is_some());
    if any(&|p| p.probability.solid_angle) {
        out.push(("solid angle", "solid_angle"));
    }
    if any(&|p| p.probability.gauss_map) {
        out.push(("Gauss map", "gauss_map"));
    }
    if any(&|p| p.probability.dynamic) {
        out.push(("simulated drops", "dynamic"));
    }
    out
}

fn probability(p: &PoseInfo, field: &str) -> Option<f64> {
    match field {
        "solid_angle" => p.probability.solid_angle,
        "gauss_map" => p.probability.gauss_map,
        _ => p.probability.dynamic,
    }
}

fn poses(a: &Analysis, hull: &Polyhedron) -> String {
    let units = a.part.units.name();
    let mut s = String::from("<h2>Stable poses</h2>\n");
    let _ = writeln!(
        s,
        "<p class=\"note\">The convex hull (the part as the table and the jaw feel it) seen from \
         two sides; each stable resting face coloured by its probability of being the face the \
         part comes to rest on when dropped (white 0, deep blue 1), other faces grey.</p>"
    );
    s.push_str(&legend());
    s.push_str("<div class=\"figs\">");
    for (label, field) in estimators(a) {
        let share = |f: FaceId| {
            a.stable_poses
                .iter()
                .find(|p| p.face == f)
                .and_then(|p| probability(p, field))
        };
        s.push_str(&fig(
            figure::hull_views(hull, &share),
            &format!("probability: {label} estimator"),
        ));
    }
    s.push_str("</div>\n");
    let est = estimators(a);
    s.push_str(
        "<table>\n<thead><tr><th>face</th><th>outward normal (part frame)</th><th>area</th>",
    );
    for (label, _) in &est {
        let _ = write!(s, "<th>P ({label})</th>");
    }
    let _ = writeln!(
        s,
        "<th>COM height ({units})</th><th>COM to nearest edge ({units})</th>\
         <th>smallest tip angle (°)</th><th class=\"l\">note</th></tr></thead><tbody>"
    );
    for (i, p) in a.stable_poses.iter().enumerate() {
        let at = |f: &str| format!("/analysis/stable_poses/{i}/{f}");
        let _ = write!(
            s,
            "<tr><td>{}</td><td>({}, {}, {})</td><td>{}</td>",
            face(&at("face"), p.face),
            num(&at("normal/0"), p.normal[0], 4),
            num(&at("normal/1"), p.normal[1], 4),
            num(&at("normal/2"), p.normal[2], 4),
            small(&at("area"), p.area, 4),
        );
        for (_, field) in &est {
            let _ = write!(
                s,
                "<td>{}</td>",
                opt(
                    &at(&format!("probability/{field}")),
                    probability(p, field),
                    4
                )
            );
        }
        let _ = writeln!(
            s,
            "<td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            num(&at("com_height"), p.com_height, 4),
            num(&at("stability_margin"), p.stability_margin, 4),
            deg(&at("min_tip_angle"), p.min_tip_angle, 2),
            match (p.marginal, p.shallow) {
                (true, _) => "marginal: the centre of mass projects within tolerance of an edge",
                (false, true) => "shallow: a part within its tolerances may not rest here",
                _ => "",
            }
        );
    }
    s.push_str("</tbody></table>\n");
    let pr = &a.probabilities;
    let _ = writeln!(
        s,
        "<p class=\"note\">Probability no face receives (the rolling ends marginal or cycles): \
         solid angle {}, Gauss map {}.</p>",
        opt(
            "/analysis/probabilities/solid_angle_undecided",
            pr.solid_angle_undecided,
            4
        ),
        opt(
            "/analysis/probabilities/gauss_map_undecided",
            pr.gauss_map_undecided,
            4
        ),
    );
    if let Some(d) = &pr.dynamic {
        let _ = writeln!(
            s,
            "<p>Simulated drops: {} trials, {} at rest; total variation to the solid-angle \
             estimator {}, to the Gauss-map estimator {} (sampling noise floor {}).</p>",
            int("/analysis/probabilities/dynamic/trials", d.trials),
            int("/analysis/probabilities/dynamic/at_rest", d.at_rest),
            opt(
                "/analysis/probabilities/dynamic/total_variation/solid_angle",
                d.total_variation.solid_angle,
                3
            ),
            opt(
                "/analysis/probabilities/dynamic/total_variation/gauss_map",
                d.total_variation.gauss_map,
                3
            ),
            num(
                "/analysis/probabilities/dynamic/total_variation/noise_floor",
                d.total_variation.noise_floor,
                3
            ),
        );
    }
    s
}

fn mechanics(a: &Analysis) -> String {
    let mut s = String::from("<h2>Push and squeeze functions</h2>\n");
    let _ = writeln!(
        s,
        "<p class=\"note\">Per stable face, seen from above with the centre of mass projected at \
         the origin. <b>Push</b>: the radius function (distance from the centre of mass to the \
         jaw line) against the jaw's push direction ψ, counter-clockwise from the face's table \
         frame x axis; a push turns the part downhill to a minimum, so every ψ in a shaded basin \
         ends with the same edge flush (red dots: the stable edges). <b>Squeeze</b>: the diameter \
         function of two parallel jaws against their orientation θ; a squeeze ends at a \
         minimum.</p>"
    );
    s.push_str("<div class=\"figs\">");
    for (i, p) in a.stable_poses.iter().enumerate() {
        if let Some(push) = &p.push {
            let flush: Vec<f64> = push
                .stable_edges
                .iter()
                .filter_map(|&e| flush_angle(&p.polygon, e))
                .collect();
            let caption = format!(
                "F{} push: {} stable edges, basins {}",
                p.face.0,
                push.stable_edges.len(),
                basins(
                    &format!("/analysis/stable_poses/{i}/push/basins"),
                    &push.basins
                )
            );
            s.push_str(&fig(
                figure::push_plot(p.face, &p.polygon, push, &flush),
                &caption,
            ));
        }
        if let Some(sq) = &p.squeeze {
            let caption = format!(
                "F{} squeeze: {} stable orientations, basins {}",
                p.face.0,
                sq.stable_orientations.len(),
                basins(
                    &format!("/analysis/stable_poses/{i}/squeeze/basins"),
                    &sq.basins
                )
            );
            s.push_str(&fig(figure::squeeze_plot(p.face, &p.polygon, sq), &caption));
        }
    }
    s.push_str("</div>\n");
    s
}

/// The jaw angle at which edge `e` of `polygon` is flush: its outward normal plus π (the push
/// direction is the edge's inward normal).
fn flush_angle(polygon: &[[f64; 2]], e: usize) -> Option<f64> {
    let a = polygon.get(e)?;
    let b = polygon.get((e + 1) % polygon.len())?;
    let normal = edge_normal(&Point2::from(*a), &Point2::from(*b));
    Some(normal + std::f64::consts::PI)
}

fn basins(path: &str, b: &[[f64; 2]]) -> String {
    b.iter()
        .enumerate()
        .map(|(k, [lo, hi])| {
            format!(
                "[{}°, {}°]",
                deg(&format!("{path}/{k}/0"), *lo, 1),
                deg(&format!("{path}/{k}/1"), *hi, 1)
            )
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The paper's Lemma (TABLES II and III) and Theorem (the α_T sweep, TABLE IV, G_S(α_T)).
fn paper(doc: &ReviewDocument) -> String {
    let a = &doc.analysis;
    let mut s = String::from("<h2>The paper's strategy</h2>\n");
    let _ = writeln!(
        s,
        "<p class=\"note\">The paper (<i>A New Practical Strategy to Localize a 3D Object \
         without Sensors</i>) pushes until every resting face has a known edge against the jaw \
         (its Lemma), then tilts about that edge, walking the part through the stable-state \
         transference graph G_S(α_T) into one loop and one face (its Theorem). α_T is the jaw's \
         turn before each tilt, relative to the direction the Lemma's pushes leave it in.</p>"
    );
    s.push_str(&lemma_section(a));
    s.push_str(&theorem_section(a));
    s.push_str(&tipping_section(a));
    s.push_str(&graph_section(doc));
    s
}

/// The Lemma: its conditions, TABLE II (φ per vertex) and TABLE III (the sorted surfaces).
fn lemma_section(a: &Analysis) -> String {
    let mut s = String::new();
    match &a.lemma {
        Some(l) => {
            let _ = writeln!(
                s,
                "<h3>Lemma</h3><p>Condition (a) {}, condition (b) {}; the Orientation-fixed \
                 Strategy has {} pushes and is {}.</p>",
                holds(l.condition_a),
                holds(l.condition_b),
                l.strategy.pushes.len(),
                if l.strategy.verified {
                    "verified by simulation"
                } else {
                    "<span class=\"bad\">not verified by simulation</span>"
                }
            );
            for f in &l.failed {
                let _ = writeln!(
                    s,
                    "<p class=\"note\">Condition ({}) fails on F{}{}: {} ({} against {}).</p>",
                    f.condition,
                    f.face,
                    f.vertex
                        .map_or(String::new(), |v| format!(" at vertex {v}")),
                    f.kind.describe(),
                    shown(f.lhs, 4),
                    shown(f.rhs, 4)
                );
            }
            s.push_str(
                "<h3>TABLE II: φ_c per vertex (radians; the smallest marked *)</h3>\n\
                 <p class=\"note\">φ_c and φ_a are the angles at a vertex between the ray from \
                 it to the projected centre of mass and the next and the previous edge, in the \
                 table's sense (counter-clockwise seen from above). The paper reads every face \
                 but S1 in the mirrored sense, so its TABLE II values of those faces are the φ_a \
                 column here (hexahedron.md, the quirks of the tables).</p>\n\
                 <table><thead><tr><th class=\"l\">surface</th><th class=\"l\">vertex</th>\
                 <th>φ_c</th><th>φ_a</th></tr></thead><tbody>\n",
            );
            for (fi, f) in l.faces.iter().enumerate() {
                for (j, v) in f.phi_c.iter().enumerate() {
                    let _ = writeln!(
                        s,
                        "<tr><td class=\"l\">{}</td><td class=\"l\">v{}</td><td>{}{}</td>\
                         <td>{}</td></tr>",
                        if j == 0 {
                            format!("F{}", f.face)
                        } else {
                            String::new()
                        },
                        f.vertices[j],
                        num(&format!("/analysis/lemma/faces/{fi}/phi_c/{j}"), *v, 4),
                        if f.min_phi_c.ties.contains(&j) {
                            "*"
                        } else {
                            ""
                        },
                        f.phi_a.get(j).map_or("—".into(), |a| num(
                            &format!("/analysis/lemma/faces/{fi}/phi_a/{j}"),
                            *a,
                            4
                        )),
                    );
                }
            }
            s.push_str("</tbody></table>\n");
            let _ = writeln!(
                s,
                "<h3>TABLE III: sorted surfaces (condition {}), ϕ_i = π/2 − min φ, m_i, \
                 Orientation-fixed Edge</h3>\n<table><thead><tr><th class=\"l\">S_b(i)</th>\
                 <th class=\"l\">surface</th><th>ϕ_i (rad)</th><th>m_i</th><th class=\"l\">edge</th>\
                 </tr></thead><tbody>",
                l.strategy.built_from
            );
            for (g, fe) in l.orientation_fixed_edges.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "<tr><td class=\"l\">S_b({})</td><td class=\"l\">F{}</td><td>{}</td><td>{}</td>\
                     <td class=\"l\">v{}v{}</td></tr>",
                    g + 1,
                    fe.face,
                    num(&format!("/analysis/lemma/phi/{g}"), l.phi[g], 4),
                    int(&format!("/analysis/lemma/m/{g}"), l.m[g]),
                    fe.vertices[0],
                    fe.vertices[1]
                );
            }
            s.push_str("</tbody></table>\n");
        }
        None => s.push_str("<p>The Lemma was not checked: a face's push function failed.</p>"),
    }
    s
}

/// The Theorem: whether it holds, at which α_T, why not, and the paper's plan.
fn theorem_section(a: &Analysis) -> String {
    let mut s = String::new();
    if let Some(t) = &a.theorem {
        let _ = writeln!(
            s,
            "<h3>Theorem</h3><p>{}: {} of {} α_T intervals give a graph with one loop whose \
             largest transitional angle is unique.{}</p>",
            if t.holds { "Holds" } else { "Does not hold" },
            t.alpha_t_intervals.len(),
            int("/analysis/theorem/sweep_intervals", t.sweep_intervals),
            t.alpha_t.map_or(String::new(), |at| format!(
                " Chosen α_T = {}° (the centre of the widest such interval); the part ends on {}.",
                deg("/analysis/theorem/alpha_t", at, 2),
                t.final_face
                    .map_or("—".into(), |f| face("/analysis/theorem/final_face", f))
            ))
        );
        if let Some(f) = &t.failed_condition {
            let (condition, reason) = f.describe();
            let _ = writeln!(
                s,
                "<p class=\"note\">The first condition that fails: {condition} ({}).</p>",
                escape(reason)
            );
        }
        if let Some(p) = &t.paper_plan {
            let _ = writeln!(
                s,
                "<p>The paper's plan: {} tilts and {} pushes, {}.</p>",
                int("/analysis/theorem/paper_plan/tilts", p.tilts),
                int("/analysis/theorem/paper_plan/pushes", p.pushes),
                if p.verified {
                    "verified by simulation"
                } else {
                    "<span class=\"bad\">not verified</span>"
                }
            );
        }
    }
    s
}

/// TABLE IV: the transitional angle of every edge of every stable face, and where a tilt past it
/// lands.
fn tipping_section(a: &Analysis) -> String {
    let mut s = String::new();
    if !a.tipping.is_empty() {
        s.push_str(
            "<h3>TABLE IV: transitional angles θ = atan(d/h) of every edge of every stable face</h3>\n\
             <p class=\"note\">Tilting about an edge past θ (d the distance from the projected \
             centre of mass to the edge, h its height) tips the part over it; the limit is the \
             largest tilt the geometry allows. <i>Lands on</i>: where the part comes to rest (the \
             device's tilt model).</p>\n<table><thead><tr><th>face</th><th>edge</th>\
             <th>θ (rad)</th><th>θ (°)</th><th>limit (°)</th><th class=\"l\">reachable</th>\
             <th>lands on</th></tr></thead><tbody>\n",
        );
        for (i, t) in a.tipping.iter().enumerate() {
            for (k, e) in t.edges.iter().enumerate() {
                let at = |x: &str| format!("/analysis/tipping/{i}/edges/{k}/{x}");
                let _ = writeln!(
                    s,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
                     <td class=\"l\">{}</td><td>{}{}</td></tr>",
                    if k == 0 {
                        face(&format!("/analysis/tipping/{i}/face"), t.face)
                    } else {
                        String::new()
                    },
                    int(&at("edge"), e.edge.0),
                    num(&at("theta"), e.theta, 4),
                    deg(&at("theta"), e.theta, 2),
                    deg(&at("limit"), e.limit, 2),
                    if e.reachable { "yes" } else { "no" },
                    e.destination
                        .face
                        .map_or("undecided".into(), |f| face(&at("destination/face"), f)),
                    if e.destination.rolled_on {
                        " (rolled on)"
                    } else {
                        ""
                    },
                );
            }
        }
        s.push_str("</tbody></table>\n");
    }
    s
}

/// The α_T sweep as a strip, and G_S(α_T) as a table of arcs and a drawing.
fn graph_section(doc: &ReviewDocument) -> String {
    let a = &doc.analysis;
    let mut s = String::new();
    if !doc.alpha_t_sweep.is_empty() {
        let chosen = doc.graph.as_ref().map(|g| g.alpha_t);
        s.push_str(&fig(
            figure::alpha_t_strip(&doc.alpha_t_sweep, chosen),
            "The α_T sweep: green, the Theorem holds; amber, one loop without a unique largest \
             θ; grey, several or no loops; dark, the graph is undefined (a push tie or a marginal \
             landing). The black line is the α_T drawn below.",
        ));
    }
    if let Some(g) = &doc.graph {
        let _ = writeln!(
            s,
            "<h3>The arcs of G_S(α_T) at α_T = {}° (interval [{}°, {}°))</h3>\
             \n<table><thead><tr><th>from</th><th>to</th><th>pivot edge</th><th>θ (rad)</th>\
             <th>θ (°)</th><th class=\"l\">reachable</th></tr></thead><tbody>",
            deg("/graph/alpha_t", g.alpha_t, 2),
            deg("/graph/interval/0", g.interval[0], 2),
            deg("/graph/interval/1", g.interval[1], 2),
        );
        for (k, arc) in g.arcs.iter().enumerate() {
            let at = |f: &str| format!("/graph/arcs/{k}/{f}");
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
                face(&at("from"), arc.from),
                face(&at("to"), arc.to),
                int(&at("pivot_edge"), arc.pivot_edge.0),
                num(&at("theta"), arc.theta, 4),
                deg(&at("theta"), arc.theta, 2),
                if arc.reachable { "yes" } else { "no: beyond the tilt limit" }
            );
        }
        s.push_str("</tbody></table>\n");
        let share = |f: FaceId| {
            a.stable_poses
                .iter()
                .find(|p| p.face == f)
                .and_then(|p| p.probability.solid_angle)
        };
        let loops: Vec<String> = g
            .loops
            .iter()
            .map(|l| {
                let f: Vec<String> = l.iter().map(|x| format!("F{}", x.0)).collect();
                format!("{{{}}}", f.join(", "))
            })
            .collect();
        s.push_str(&fig(
            figure::graph_drawing(g, &share),
            &format!(
                "G_S(α_T): an arrow per stable face to the face a tilt past its transitional \
                 angle lands on, labelled with that angle; loops (red): {}{}",
                if loops.is_empty() {
                    "none".into()
                } else {
                    loops.join(" ")
                },
                g.undefined
                    .as_deref()
                    .map_or(String::new(), |u| format!("; undefined: {}", escape(u)))
            ),
        ));
    }
    s
}

fn plan(doc: &ReviewDocument) -> String {
    let a = &doc.analysis;
    let Some(p) = &a.plan else {
        return String::new();
    };
    let units = a.part.units.name();
    let r = &p.result;
    let mut s = String::from("<h2>The plan</h2>\n");
    let _ = writeln!(
        s,
        "<p class=\"note\">Conventions: a push turns the jaw by α relative to its current \
         direction, counter-clockwise seen from above, then pushes; a tilt turns the part by θ \
         about the edge along the jaw, lifting the resting face, and releases it. Step 0 is the \
         initial push, which leaves every face with a stable edge flush. Every angle in the \
         interval has the same effect on every state the part may be in.</p>"
    );
    let steps = if r.final_state.is_some() {
        Some(("/analysis/plan/steps", &r.steps))
    } else {
        r.without_plan
            .as_ref()
            .and_then(|w| w.partial.as_ref())
            .map(|pp| ("/analysis/plan/without_plan/partial/steps", &pp.steps))
    };
    if let Some(f) = &r.final_state {
        let _ = writeln!(
            s,
            "<p>Final pose: {} on the table with its edge {} against the jaw{}. Symmetry group \
             order {}.</p>",
            face("/analysis/plan/final/face", f.face),
            int("/analysis/plan/final/edge", f.edge.0),
            if name(&r.goal) == "unique" {
                ""
            } else {
                " (or an image of it under the part's symmetry)"
            },
            int("/analysis/plan/symmetry_order", r.symmetry_order),
        );
    }
    if let Some(w) = &r.without_plan {
        s.push_str("<h3>What the device can still do</h3>");
        if let Some(reason) = &r.reason {
            let _ = writeln!(s, "<p>Why no plan exists: {}</p>", escape(reason));
        }
        if let Some(d) = &r.dead_pair {
            s.push_str(&dead_pair(d));
        }
        if let Some(pp) = &w.partial {
            let _ = writeln!(
                s,
                "<p>The partial plan below ({} steps) leaves the part in one of {} poses{} \
                 (lower bound {}):</p><table><thead><tr><th>face</th><th>edge</th>\
                 <th>probability</th><th>initial states</th></tr></thead><tbody>",
                pp.steps.len(),
                int("/analysis/plan/without_plan/partial/k", pp.k),
                if pp.fewest {
                    ", the fewest possible"
                } else {
                    ""
                },
                int(
                    "/analysis/plan/without_plan/partial/k_lower_bound",
                    pp.k_lower_bound
                ),
            );
            for (i, f) in pp.finals.iter().enumerate() {
                let at = |x: &str| format!("/analysis/plan/without_plan/partial/finals/{i}/{x}");
                let _ = writeln!(
                    s,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    face(&at("face"), f.face),
                    f.edge.map_or("rolled".into(), |e| int(&at("edge"), e.0)),
                    opt(&at("probability"), f.probability, 4),
                    int(&at("initial_states"), f.initial_states)
                );
            }
            s.push_str("</tbody></table>");
        }
        if !w.closed_classes.is_empty() {
            s.push_str(
                "<p>Closed classes (sets of states no command leaves; a plan ends with at least \
                 one pose per class holding an initial state):</p><table><thead><tr>\
                 <th class=\"l\">faces</th><th>states</th><th>initial states</th>\
                 <th>probability</th></tr></thead><tbody>",
            );
            for (i, c) in w.closed_classes.iter().enumerate() {
                let at = |x: &str| format!("/analysis/plan/without_plan/closed_classes/{i}/{x}");
                let faces: Vec<String> = c.faces.iter().map(|f| format!("F{}", f.0)).collect();
                let _ = writeln!(
                    s,
                    "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    faces.join(", "),
                    int(&at("states"), c.states),
                    int(&at("initial_states"), c.initial_states),
                    opt(&at("probability"), c.probability, 4)
                );
            }
            s.push_str("</tbody></table>");
        }
    }
    if let Some((path, steps)) = steps {
        s.push_str(
            "<table><thead><tr><th>step</th><th class=\"l\">action</th><th>angle (°)</th>\
             <th>interval (°)</th><th>width (°)</th></tr></thead><tbody>\n",
        );
        for (k, st) in steps.iter().enumerate() {
            let at = |x: &str| format!("{path}/{k}/{x}");
            let _ = writeln!(
                s,
                "<tr><td>{k}</td><td class=\"l\">{}</td><td>{}</td><td>[{}, {}]</td><td>{}</td></tr>",
                name(&st.action),
                deg(&at("angle"), st.angle, 3),
                deg(&at("interval/0"), st.interval[0], 3),
                deg(&at("interval/1"), st.interval[1], 3),
                shown((st.interval[1] - st.interval[0]).to_degrees(), 3),
            );
        }
        s.push_str("</tbody></table>\n");
    }
    if let Some(sb) = &doc.storyboard {
        s.push_str(&storyboard(a, sb));
    }
    if let Some(l) = &p.lift {
        let _ = writeln!(
            s,
            "<p class=\"note\">Pushes slide the part only on a table with friction below {}: \
             above it the jaw lifts the part over its far edge at step {} (F{} with {} \
             against the jaw).</p>",
            num("/analysis/plan/lift/friction", l.friction, 3),
            int("/analysis/plan/lift/step", l.step),
            l.face.0,
            l.contact()
        );
    }
    if let Some(k) = &p.kick {
        let verdict = if k.exceeded {
            "<span class=\"bad\">the device's jaw is faster: that push may tip the part over</span> \
             (a slower jaw, or the simulator, tells)"
                .to_string()
        } else if k.fragile {
            format!(
                "<span class=\"bad\">fragile</span>: the device's jaw is slower, but a part within \
                 its tolerances may have a push clear of its impact only below {} diagonals/s, so \
                 that push may tip it over",
                num("/analysis/plan/kick/speed_at_tolerance", k.speed_at_tolerance, 3)
            )
        } else {
            "the device's jaw is slower, so the pushes' impacts are clear of tipping the part, \
             also within the part's tolerances"
                .to_string()
        };
        let _ = writeln!(
            s,
            "<p class=\"note\">Jaw impact: pushes are clear of their impact below a jaw speed of \
             {} diagonals/s (step {}, on F{}; the device's jaw: {}; speeds of the part scaled to a \
             1 m diagonal): {verdict}.</p>",
            num("/analysis/plan/kick/speed", k.speed, 3),
            int("/analysis/plan/kick/step", k.step),
            k.face.0,
            num("/analysis/plan/kick/jaw_speed", k.jaw_speed, 3),
        );
    }
    if let Some(r) = &p.jaw_reach {
        let verdict = if r.narrow {
            "<span class=\"bad\">the device's jaw is narrower</span>: met centred on the centre of \
             mass it may miss points the model touches and push a corner instead, which the model \
             does not describe (the simulator tells)"
                .to_string()
        } else if r.fragile {
            format!(
                "<span class=\"bad\">fragile</span>: the device's jaw is wide enough for the part \
                 as drawn, but a part within its tolerances needs {} diagonals",
                num(
                    "/analysis/plan/jaw_reach/needed_at_tolerance",
                    r.needed_at_tolerance,
                    3
                )
            )
        } else {
            "the device's jaw is wider, also for every part within its tolerances (the model does \
             not bound the part's drift along the jaw while it turns)"
                .to_string()
        };
        let _ = writeln!(
            s,
            "<p class=\"note\">Jaw reach: the pushes and squeezes reach every point the model \
             touches with a jaw at least {} diagonals wide, met centred on the centre of mass \
             (step {}, on F{}; the device's jaw: {}): {verdict}.</p>",
            num("/analysis/plan/jaw_reach/needed", r.needed, 3),
            int("/analysis/plan/jaw_reach/step", r.step),
            r.face.0,
            num("/analysis/plan/jaw_reach/width", r.width, 3),
        );
    }
    if let Some(c) = &p.jaw_contact {
        let _ = write!(
            s,
            "<p class=\"note\">Jaw contact: the jaw meets the part up to {} {units} beyond a \
             flush edge (step {}, F{} with edge {} against the jaw{}). ",
            num("/analysis/plan/jaw_contact/overhang", c.overhang, 4),
            int("/analysis/plan/jaw_contact/step", c.step),
            c.face.0,
            c.edge,
            if c.beyond_tolerance {
                ", outside the resting face"
            } else {
                ", within the part's tolerance"
            }
        );
        match c.first_disagreement {
            Some(d) => {
                let _ = writeln!(
                    s,
                    "<span class=\"bad\">{} of {} pushes end otherwise for the jaw's footprint \
                     at the numerical tolerance than in the model</span>, the first at step {} on \
                     F{}: the model pushes the footprint reduced at the part's tolerance, and the \
                     detail below it decides there; the simulator is the check.</p>",
                    int("/analysis/plan/jaw_contact/disagree", c.disagree),
                    int("/analysis/plan/jaw_contact/pushes", c.pushes),
                    d.step,
                    d.face.0
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "Every one of its {} pushes ends for the jaw's footprint as in the model.</p>",
                    int("/analysis/plan/jaw_contact/pushes", c.pushes)
                );
            }
        }
    }
    s
}

/// What each kind of action does to the dead pair: one row per kind.
fn dead_pair(d: &DeadPair) -> String {
    let state = |p: &PairState| match p.edge {
        Some(e) => format!("F{} with edge {e} along the jaw", p.face.0),
        None => format!("F{} rolled", p.face.0),
    };
    let mut s = format!(
        "<p>The pair {} and {} from itself: what each kind of action does to both (the rest of \
         a parameter's range is undecided on one of them or both: within the device's accuracy, \
         the jaw friction's band or the tolerances of a critical value, a landing the tolerances \
         may change, or a push that lifts the part).</p><table><thead><tr><th class=\"l\">action\
         </th><th>intervals decided on both</th><th>their width (°)</th><th>of (°)</th>\
         <th>keep them apart</th><th>one state, no goal</th></tr></thead><tbody>\n",
        state(&d.states[0]),
        state(&d.states[1])
    );
    for (i, a) in d.actions.iter().enumerate() {
        let at = |x: &str| format!("/analysis/plan/dead_pair/actions/{i}/{x}");
        let _ = writeln!(
            s,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            name(&a.kind),
            int(&at("intervals"), a.intervals),
            deg(&at("decided"), a.decided, 1),
            deg(&at("range"), a.range, 1),
            int(&at("apart"), a.apart),
            int(&at("no_goal"), a.no_goal),
        );
    }
    s.push_str("</tbody></table>\n");
    s
}

/// The nearby devices of a part without a plan: one row per setting changed.
fn nearby(devices: &[NearbyDevice]) -> String {
    let mut s = String::from(
        "<h3>Nearby devices</h3><p class=\"note\">The plan search with one setting of the device \
         changed and every other as analysed.</p><table><thead><tr><th class=\"l\">setting</th>\
         <th>analysed</th><th>tried</th><th class=\"l\">status</th><th>length</th>\
         <th class=\"l\">verified</th><th>partial plan's final poses</th></tr></thead><tbody>\n",
    );
    for (i, d) in devices.iter().enumerate() {
        let at = |x: &str| format!("/analysis/nearby/{i}/{x}");
        let (setting, from, to) = match d.change {
            Change::Accuracy { from_deg, to_deg } => (
                "jaw and tilt accuracy (± °)",
                num(&at("change/from_deg"), from_deg, 2),
                num(&at("change/to_deg"), to_deg, 2),
            ),
            Change::MaxTilt { from_deg, to_deg } => (
                "largest tilt (°)",
                num(&at("change/from_deg"), from_deg, 1),
                num(&at("change/to_deg"), to_deg, 1),
            ),
            Change::Squeezes => ("squeezes", "no".to_string(), "yes".to_string()),
            Change::TableFriction { from, to } => (
                "table friction",
                num(&at("change/from"), from, 3),
                num(&at("change/to"), to, 3),
            ),
            Change::JawHeight { from, to } => (
                "jaw height (diagonals)",
                num(&at("change/from"), from, 3),
                num(&at("change/to"), to, 3),
            ),
        };
        let _ = writeln!(
            s,
            "<tr><td class=\"l\">{setting}</td><td>{from}</td><td>{to}</td><td class=\"l\">{}</td>\
             <td>{}</td><td class=\"l\">{}</td><td>{}</td></tr>",
            if d.orients() {
                format!("<span class=\"good\">{}</span>", name(&d.status))
            } else {
                name(&d.status)
            },
            d.length.map_or("—".into(), |l| int(&at("length"), l)),
            if d.verified { "yes" } else { "no" },
            d.partial_k.map_or("—".into(), |k| int(&at("partial_k"), k)),
        );
    }
    s.push_str("</tbody></table>\n");
    s
}

fn storyboard(a: &Analysis, sb: &Storyboard) -> String {
    let mut s = String::new();
    let polygon = |f: FaceId| {
        a.stable_poses
            .iter()
            .find(|p| p.face == f)
            .map(|p| p.polygon.as_slice())
    };
    let _ = writeln!(
        s,
        "<h3>Storyboard{}</h3><p class=\"note\">One start followed (the most probable face, \
         {} with edge {} against the jaw after the initial push; {} states in all). Each \
         picture: the resting face from above, the jaw below it pushing up, the edge against \
         the jaw red, the centre of mass a cross; dashed, the face before the step turned with \
         the jaw. A tilt turns the part about the tilt axis, the red edge of the picture before \
         it, lifting the resting face by the tilt angle. Under each: the belief, the number of \
         states the part may be in after the step.</p><div class=\"figs\">",
        if sb.kind == StoryKind::Partial {
            " of the partial plan"
        } else {
            ""
        },
        face("/storyboard/start/face", sb.start.face),
        sb.start
            .edge
            .map_or("none".into(), |e| int("/storyboard/start/edge", e.0)),
        int("/storyboard/initial_states", sb.initial_states),
    );
    let mut before = sb.start;
    if let Some(poly) = polygon(sb.start.face) {
        s.push_str(&fig(
            figure::step_picture(poly, &sb.start, None, "after the initial push"),
            "step 0: push",
        ));
    }
    for (k, st) in sb.steps.iter().enumerate() {
        let at = |x: &str| format!("/storyboard/steps/{k}/{x}");
        let Some(poly) = polygon(st.pose.face) else {
            continue;
        };
        let old = match st.action {
            StepKind::Tilt => None,
            _ => polygon(before.face).map(|p| (p, before.jaw + st.angle)),
        };
        let caption = format!(
            "{} {} {:.1}°",
            st.index,
            name(&st.action),
            st.angle.to_degrees()
        );
        let text = format!(
            "step {}: {} {}° in [{}°, {}°]; now F{} edge {}; belief {} states",
            int(&at("index"), st.index),
            name(&st.action),
            deg(&at("angle"), st.angle, 2),
            deg(&at("interval/0"), st.interval[0], 2),
            deg(&at("interval/1"), st.interval[1], 2),
            st.pose.face.0,
            st.pose.edge.map_or("none".into(), |e| e.to_string()),
            int(&at("states_after"), st.states_after)
        );
        s.push_str(&fig(
            figure::step_picture(poly, &st.pose, old, &caption),
            &text,
        ));
        before = st.pose;
    }
    s.push_str("</div>\n");
    s
}

fn robustness(a: &Analysis) -> String {
    let mut s = String::new();
    let Some(p) = &a.plan else {
        return s;
    };
    let units = a.part.units.name();
    s.push_str("<h2>Robustness</h2>\n");
    s.push_str(&margins(p, units));
    if let Some(points) = &a.pareto {
        s.push_str(
            "<h3>Plan length against the device's accuracy</h3><p class=\"note\">The shortest \
             plan when jaw turns and tilts are both within ±accuracy (other settings as \
             analysed).</p><table><thead><tr><th>accuracy (°)</th><th class=\"l\">status</th>\
             <th>length</th><th class=\"l\">shortest</th><th class=\"l\">verified</th>\
             <th>partial plan's final poses</th></tr></thead><tbody>\n",
        );
        for (i, p) in points.iter().enumerate() {
            let at = |x: &str| format!("/analysis/pareto/{i}/{x}");
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td>\
                 <td class=\"l\">{}</td><td>{}</td></tr>",
                num(&at("accuracy_deg"), p.accuracy_deg, 2),
                name(&p.status),
                p.length.map_or("—".into(), |l| int(&at("length"), l)),
                if p.shortest { "yes" } else { "no" },
                if p.verified { "yes" } else { "no" },
                p.partial_k.map_or("—".into(), |k| int(&at("partial_k"), k)),
            );
        }
        s.push_str("</tbody></table>\n");
    }
    if let Some(devices) = a.nearby.as_ref().filter(|d| !d.is_empty()) {
        s.push_str(&nearby(devices));
    }
    if let Some(st) = &a.stability {
        let _ = writeln!(
            s,
            "<p>Verdict stability: the verdict (status <code>{}</code>, goal <code>{}</code>) re-derived on {} copies with \
             vertices moved within {} {units} and the centre of mass within {} {units}: {} agree \
             (share {}){}.</p>",
            name(&st.nominal.status),
            name(&st.nominal.goal),
            int("/analysis/stability/copies", st.copies),
            small("/analysis/stability/vertex_radius", st.vertex_radius, 4),
            small("/analysis/stability/com_radius", st.com_radius, 4),
            int("/analysis/stability/agree", st.agree),
            num("/analysis/stability/share", st.share, 3),
            if st.fragile {
                ": <span class=\"bad\">fragile</span>"
            } else {
                ""
            }
        );
    }
    if let Some(sim) = &a.simulation {
        let _ = writeln!(
            s,
            "<p>In the rigid-body simulator: {} trials, success {} (95 % interval {} to {}).</p>",
            int("/analysis/simulation/trials", sim.trials),
            num("/analysis/simulation/success/share", sim.success.share, 3),
            num("/analysis/simulation/success/low", sim.success.low, 3),
            num("/analysis/simulation/success/high", sim.success.high, 3),
        );
        if !sim.failures.is_empty() {
            s.push_str("<ul>");
            for (i, (kind, n)) in sim.failures.iter().enumerate() {
                let _ = write!(
                    s,
                    "<li>{}: {}</li>",
                    name(kind),
                    int(&format!("/analysis/simulation/failures/{i}/1"), *n)
                );
            }
            s.push_str("</ul>");
        }
        let topples = &sim.push_topples;
        if topples.trials > 0 {
            let trials = int("/analysis/simulation/push_topples/trials", topples.trials);
            let flagged = int(
                "/analysis/simulation/push_topples/kick_exceeded",
                topples.kick_exceeded,
            );
            let _ = writeln!(
                s,
                "<p class=\"note\">Toppled during a push: {trials} trials, {flagged} of them from \
                 faces whose kick speed is below the jaw's speed (the impact the plan's jaw \
                 impact line warns of); the others rested on faces the impact rule calls \
                 clear.</p>"
            );
        }
        let _ = writeln!(
            s,
            "<p class=\"note\">Drift along the jaw (the centre of mass from the jaw's centre line, \
             largest per trial over its pushes and squeezes): median {}, largest {} diagonals. A \
             jaw narrower than twice this lets the part slide off.</p>",
            num("/analysis/simulation/drift/median", sim.drift.median, 3),
            num("/analysis/simulation/drift/max", sim.drift.max, 3),
        );
    }
    s
}

/// The plan's margins: each error kind alone and jointly, the re-centred plan, the Monte Carlo
/// check.
fn margins(p: &PlanDocument, units: &str) -> String {
    let mut s = String::new();
    match &p.margin {
        Some(PlanMargin::Computed(m)) => {
            let mp = "/analysis/plan/margin";
            let _ = writeln!(
                s,
                "<p>Margins: the largest errors under which every state still ends in the \
                 claimed pose (linearised conic program, Clarabel; status <code>{}</code>).</p>\
                 <table><thead><tr><th class=\"l\">error</th><th>alone</th><th>jointly</th></tr>\
                 </thead><tbody>",
                name(&m.margin.status)
            );
            let sep = m.separate.as_ref();
            let _ = writeln!(
                s,
                "<tr><td class=\"l\">every jaw turn (°)</td><td>{}</td><td>{}</td></tr>\
                 <tr><td class=\"l\">every tilt (°)</td><td>{}</td><td>{}</td></tr>\
                 <tr><td class=\"l\">centre of mass ({units})</td><td>{}</td><td>{}</td></tr>\
                 <tr><td class=\"l\">centre of mass (of the diagonal)</td><td>{}</td><td>—</td></tr>",
                opt_small(&format!("{mp}/separate/jaw_deg"), sep.and_then(|x| x.jaw_deg), 4),
                opt_small(&format!("{mp}/angle_deg"), m.margin.angle_deg, 4),
                opt_small(&format!("{mp}/separate/tilt_deg"), sep.and_then(|x| x.tilt_deg), 4),
                opt_small(&format!("{mp}/tilt_deg"), m.margin.tilt_deg, 4),
                opt_small(&format!("{mp}/separate/com"), sep.and_then(|x| x.com), 4),
                opt_small(&format!("{mp}/com"), m.margin.com, 4),
                opt_small(&format!("{mp}/separate/com_rel"), sep.and_then(|x| x.com_rel), 6),
            );
            s.push_str("</tbody></table>\n");
            if let Some(b) = &m.margin.binding {
                let _ = writeln!(s, "<p class=\"note\">Binding condition: {}.</p>", escape(b));
            }
            let _ =
                writeln!(
                s,
                "<p>Re-centred plan (the angles that maximise the joint margin): jaw ±{}°, tilt \
                 ±{}°.</p>",
                opt_small(&format!("{mp}/recentred/angle_deg"), m.recentred.margin.angle_deg, 4),
                opt_small(&format!("{mp}/recentred/tilt_deg"), m.recentred.margin.tilt_deg, 4),
            );
            if let Some(mc) = &m.monte_carlo {
                let _ =
                    writeln!(
                    s,
                    "<p>Monte Carlo check of the linearisation, {} draws per factor: at {} × the \
                     margin {} of the draws succeed; at {} × the margin {} fail.</p>",
                    int(&format!("{mp}/monte_carlo/draws"), mc.draws),
                    num(&format!("{mp}/monte_carlo/inside_factor"), mc.inside_factor, 2),
                    num(
                        &format!("{mp}/monte_carlo/inside_success_rate"),
                        mc.inside_success_rate,
                        3
                    ),
                    num(&format!("{mp}/monte_carlo/outside_factor"), mc.outside_factor, 2),
                    num(
                        &format!("{mp}/monte_carlo/outside_failure_rate"),
                        mc.outside_failure_rate,
                        3
                    ),
                );
            }
        }
        Some(PlanMargin::Failed { reason, .. }) => {
            let _ = writeln!(
                s,
                "<p class=\"bad\">Margins not computed: {}</p>",
                escape(reason)
            );
        }
        None => s.push_str("<p>Margins not computed (no found plan).</p>\n"),
    }
    s
}

/// The file name of the part report of the part at `path` in a library's report folder: the
/// file's name and 8 hex digits of the SHA-256 of the whole path (two parts of one name in
/// different folders get different reports), `.html`.
pub fn part_report_name(path: &str) -> String {
    use sha2::{Digest, Sha256};
    let base = std::path::Path::new(path)
        .file_name()
        .map_or_else(|| "part".to_string(), |n| n.to_string_lossy().into_owned());
    let base: String = base
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let hash: String = Sha256::digest(path.as_bytes())
        .iter()
        .take(4)
        .map(|b| format!("{b:02x}"))
        .collect();
    format!("{base}-{hash}.html")
}

/// The batch analyzer of `sensorless batch --report`: [`crate::batch::analyzer`]'s analysis,
/// and the part's report written into `dir` ([`part_report_name`]) as a side product. A report
/// that cannot be written is a warning of the row's analysis, never a lost row.
pub fn part_report_analyzer(options: AnalyzeOptions, dir: std::path::PathBuf) -> Analyzer {
    std::sync::Arc::new(move |path, part_options, deadline| {
        let part =
            Part::load_until(path, part_options, deadline).map_err(|e| RowError::part(path, e))?;
        let analysis = analyze_until(&part, &options, deadline)
            .map_err(|i| RowError::timeout(path, i.stage))?;
        let mut doc = review_document(&part, path, &options, analysis, None);
        let html = part_report(&doc, &part.hull);
        let file = dir.join(part_report_name(&path.display().to_string()));
        if let Err(e) = crate::output::write_atomically(&file, |w| {
            std::io::Write::write_all(w, html.as_bytes())
        }) {
            doc.analysis.warnings.push(format!(
                "the part report {} could not be written: {e}",
                file.display()
            ));
        }
        Analyzed::analysis(path, &doc.analysis)
    })
}
