//! `sensorless plan`: the shortest sensorless plan of one part, its margins, and the paper's plan
//! length beside it.

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::{bail, Result};

use sensorless::analysis::{plan_report, PlanDocument, PlanReportOptions};
use sensorless::hull::FaceId;
use sensorless::margin::MarginOptions;
use sensorless::part::Part;
use sensorless::plan::AccuracyPoint;
use sensorless::plan::{ActionSet, DeviceLimits, PlanOptions, PlanStatus};
use sensorless::pose::EdgeId;

use super::args::PlanArgs;

pub fn run(a: &PlanArgs) -> Result<ExitCode> {
    let options = a.part.options()?;
    let Some(part) = super::load_part(&a.part.path, &options, a.json)? else {
        return Ok(ExitCode::from(1));
    };
    let plan_options = plan_options(a)?;
    let units = part.mesh.units.name();
    let report = PlanReportOptions {
        margin: (!a.no_margin).then(|| MarginOptions::default().vertex_weight(a.vertex_weight)),
        pareto: a.pareto,
        nearby: a.nearby,
        recentre: a.robust,
    };
    let out = match plan_report(&part, &plan_options, &report) {
        Ok(r) => r,
        Err(e) => bail!("{}: {e}", a.part.path.display()),
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!(
            "{}{}",
            sensorless::report::render_tolerances(&out.tolerances, units),
            human(&out.doc, units, &part)
        );
        if let Some(p) = &out.pareto {
            print!("{}", human_pareto(p, plan_options.device.jaw_friction));
        }
        if let Some(n) = &out.nearby {
            print!("{}", sensorless::report::render_nearby(n));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The length-against-accuracy table of `--pareto`.
fn human_pareto(points: &[AccuracyPoint], jaw_friction: f64) -> String {
    let mut s = format!(
        "\nlength against accuracy (jaw turns and tilts both within ±accuracy; other settings as \
         given, so pushes also keep the jaw friction's ±{:.2}° from every breakpoint):\n",
        jaw_friction.atan().to_degrees()
    );
    for p in points {
        let what = match p.status {
            PlanStatus::Found => format!(
                "{} steps{}{}",
                p.length.unwrap_or(0),
                if p.shortest {
                    " (shortest)"
                } else {
                    " (not proven shortest)"
                },
                if p.verified { "" } else { ", NOT verified" }
            ),
            PlanStatus::NotOrientable => "no plan exists".into(),
            PlanStatus::BudgetExhausted => "none found within the budget".into(),
            PlanStatus::NoStablePose => "no stable pose".into(),
        };
        let partial = match (p.partial_k, p.partial_fewest) {
            (Some(k), Some(fewest)) => format!(
                "; a partial plan ends in {k} poses{}",
                if fewest { " (the fewest)" } else { "" }
            ),
            _ => String::new(),
        };
        let _ = writeln!(s, "  ±{:<5}°  {what}{partial}", p.accuracy_deg);
    }
    s
}

/// The planner options of the command line, checked.
fn plan_options(a: &PlanArgs) -> Result<PlanOptions> {
    let mut o = PlanOptions::default().device(a.device.device()?);
    if let Some(n) = a.budget {
        o = o.budget_beliefs(n);
    }
    if let Some(s) = a.budget_seconds {
        o = o.budget_seconds(s);
    }
    if let Some(n) = a.budget_work {
        o = o.budget_work(n);
    }
    let actions = parse_actions(&a.actions)?;
    o.actions = actions;
    o = o.limits(DeviceLimits {
        max_rotation: a.max_rotation.to_radians(),
        rotation_step: a.rotation_step.map(f64::to_radians),
        tilt_step: a.tilt_step.map(f64::to_radians),
    });
    if let Err(e) = o.validate() {
        bail!("{e}");
    }
    Ok(o)
}

/// `push,tilt,squeeze` (any subset, any order) as an [`ActionSet`].
pub fn parse_actions(list: &str) -> Result<ActionSet> {
    let mut set = ActionSet {
        push: false,
        tilt: false,
        squeeze: false,
    };
    for k in list.split(',').map(str::trim).filter(|k| !k.is_empty()) {
        match k {
            "push" => set.push = true,
            "tilt" => set.tilt = true,
            "squeeze" => set.squeeze = true,
            other => bail!(
                "--actions takes a comma-separated subset of push,tilt,squeeze; got {other:?}"
            ),
        }
    }
    Ok(set)
}

/// `--robust`: the plan with the re-centred angles of the margin LP (b), when it has them.
/// Face `face` of `part` with edge `edge` of its table-frame polygon, described on the part: the
/// face's outward normal and area, the edge's end points (part frame) and length.
fn describe_pose(part: &Part, face: FaceId, edge: EdgeId, units: &str) -> String {
    let f = part.hull.face(face);
    let n = f.normal;
    let mut s = format!(
        "face {} (outward normal ({:.3}, {:.3}, {:.3}) in the part frame, area {:.4} {units}²) on \
         the table",
        face.0, n.x, n.y, n.z, f.area
    );
    let land = part.landscape();
    if let Some(rf) = land.faces.iter().find(|r| r.face == face) {
        if edge.0 < rf.len() {
            let [a, b] = rf.edge_vertices(edge);
            let (a, b) = (part.hull.vertices[a], part.hull.vertices[b]);
            let _ = write!(
                s,
                ", its edge {edge} from ({:.4}, {:.4}, {:.4}) to ({:.4}, {:.4}, {:.4}) (part \
                 frame, length {:.4} {units}) along the jaw",
                a.x,
                a.y,
                a.z,
                b.x,
                b.y,
                b.z,
                (b - a).norm()
            );
            return s;
        }
    }
    let _ = write!(s, ", its edge {edge} along the jaw");
    s
}

fn human(doc: &PlanDocument, units: &str, part: &Part) -> String {
    let r = &doc.result;
    let mut s = String::new();
    let status = match r.status {
        PlanStatus::Found => "found",
        PlanStatus::NotOrientable => "none exists in this model",
        PlanStatus::BudgetExhausted => "none found within the search budget",
        PlanStatus::NoStablePose => "the part has no stable pose at its tolerances",
    };
    let goal = match r.goal {
        sensorless::plan::Goal::Unique => "one pose".to_string(),
        sensorless::plan::Goal::UniqueUpToSymmetry => format!(
            "one pose up to the part's symmetry (a rotation group of order {})",
            r.symmetry_order
        ),
    };
    let _ = writeln!(
        s,
        "plan: {status}; goal: {goal}; {} stable faces{}",
        r.stable_faces,
        if r.tentative_faces > 0 {
            format!(
                " and {} on which the part may rest within its centre-of-mass uncertainty",
                r.tentative_faces
            )
        } else {
            String::new()
        }
    );
    if !r.steps.is_empty() {
        let _ = writeln!(
            s,
            "steps, in degrees: a push turns the jaw from its current direction (counter-clockwise \
             seen from above) and pushes; a tilt turns the part about the ground edge along the \
             jaw, lifting the face it rests on"
        );
    }
    for (i, st) in r.steps.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {:>2}. {:<7} {:>9.3}°   (any in [{:.3}°, {:.3}°])",
            i + 1,
            format!("{:?}", st.action).to_lowercase(),
            st.angle.to_degrees(),
            st.interval[0].to_degrees(),
            st.interval[1].to_degrees()
        );
    }
    if let Some(f) = &r.final_state {
        let _ = writeln!(
            s,
            "final pose: {}",
            describe_pose(part, f.face, f.edge, units)
        );
    }
    if let Some(l) = r.length {
        let _ = writeln!(
            s,
            "length {l} ({}), replay confirms it: {}; the paper's plan: {}",
            match (r.shortest, r.cost_lower_bound) {
                (true, _) => "shortest".to_string(),
                (false, Some(lb)) => format!(
                    "not proven shortest: cost {} after the initial push, a shortest plan costs ≥ {lb}",
                    r.cost.unwrap_or(0)
                ),
                (false, None) => "not proven shortest".to_string(),
            },
            if r.verified { "yes" } else { "NO" },
            r.paper_length
                .map(|p| format!("{p} steps"))
                .unwrap_or_else(|| "not applicable (its conditions fail)".into())
        );
    }
    if let Some(reason) = &r.reason {
        let _ = writeln!(s, "reason: {reason}");
    }
    if let Some(d) = &r.dead_pair {
        s.push_str(&sensorless::report::render_dead_pair(d));
    }
    if let Some(w) = &r.without_plan {
        s.push_str(&sensorless::report::render_without_plan(w));
    }
    if r.status == sensorless::plan::PlanStatus::Found {
        s.push_str(&sensorless::report::render_lift(doc.lift.as_ref()));
        s.push_str(&sensorless::report::render_kick(doc.kick.as_ref()));
        s.push_str(&sensorless::report::render_jaw_reach(
            doc.jaw_reach.as_ref(),
        ));
    }
    if let Some(m) = &doc.margin {
        s.push_str(&sensorless::report::render_margin(m, units));
    }
    s
}
