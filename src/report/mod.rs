//! Human-readable views of the analysis documents: plain text for the terminal (this module) and
//! the self-contained HTML review reports ([`part_report`], pictures from [`hull_views`]). Every number shown
//! is a field of the JSON document ([`crate::analysis::Analysis`]); nothing is computed for display
//! only except unit conversions (radians → degrees).

mod figure;
mod html;

pub use figure::{
    alpha_t_strip, css_colour, design_bars, graph_drawing, histogram, hull_views,
    probability_colour, push_plot, squeeze_plot, step_picture, FigureError,
};
pub use html::{
    escape, library_report, part_report, part_report_analyzer, part_report_name, parts_dir,
    sweep_report, verdict_of, write_library_report, LibraryPart,
};

use std::fmt::Write;

use crate::analysis::{
    Analysis, PerturbedOutcome, PerturbedSummary, PlanDocument, PlanMargin, ToleranceInfo,
};
use crate::hull::FaceId;
use crate::impact::PlanKick;
use crate::lift::{JawContact, PlanLift};
use crate::margin::Margin;
use crate::plan::DeadPair;
use crate::plan::NearbyDevice;
use crate::plan::{FinalPose, PlanStatus, Step, StepKind, WithoutPlan};
use crate::planar::render_tables;
use crate::planar::LemmaReport;
use crate::pose::EdgeId;
use crate::reach::JawReach;
use crate::simulation::Drift;
use crate::simulation::DropDistribution;
use crate::simulation::PlanSimulation;
use crate::simulation::PushTopples;
use crate::transfer::TheoremReport;

fn yes_no(b: bool) -> &'static str {
    if b {
        "holds"
    } else {
        "fails"
    }
}

/// The `analyze` summary: part, mass, hull and the stable-pose table, then the Lemma, the
/// Theorem, the plan and what was asked for beside it.
pub fn render_analysis(a: &Analysis) -> String {
    let mut s = render_part(a);
    s.push_str(&render_poses(a));
    if let Some(l) = &a.lemma {
        s.push_str(&render_lemma(l));
    }
    if let Some(t) = &a.theorem {
        s.push_str(&render_theorem(t));
    }
    if let Some(p) = &a.plan {
        s.push_str(&render_plan_summary(p));
    }
    if let Some(n) = &a.nearby {
        s.push_str(&render_nearby(n));
    }
    if let Some(sim) = &a.simulation {
        let _ = writeln!(s, "\nthe plan in the rigid-body simulator:");
        s.push_str(&render_simulation(sim));
        s.push_str(&render_jaw_sizing(
            a.plan.as_ref().and_then(|p| p.jaw_reach.as_ref()),
            &sim.drift,
        ));
    }
    for w in &a.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

/// The part, mass, hull and tolerance lines of the `analyze` summary.
fn render_part(a: &Analysis) -> String {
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
    s.push_str(&render_tolerances(&a.tolerances, units));
    s
}

/// The stable-pose table of the `analyze` summary, with the drop distribution and the perturbed
/// averages when they were asked for.
fn render_poses(a: &Analysis) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "\nstable poses: {}", a.stable_poses.len());
    let dynamic = a.probabilities.dynamic.as_ref();
    let _ = writeln!(
        s,
        "{:>5}  {:>26}  {:>10}  {:>10}  {:>10}{}  {:>10}  {:>8}  {:>5}  note",
        "face",
        "normal",
        "area",
        "P(solid)",
        "P(gauss)",
        if dynamic.is_some() { "  P(drops)" } else { "" },
        "COM h",
        "margin",
        "tip°"
    );
    for p in &a.stable_poses {
        let prob = |x: Option<f64>| x.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into());
        let _ = writeln!(
            s,
            "{:>5}  ({:>7.4}, {:>7.4}, {:>7.4})  {:>10.4}  {:>10}  {:>10}{}  {:>10.4}  {:>8.4}  {:>5.1}  {}",
            p.face.0,
            p.normal[0],
            p.normal[1],
            p.normal[2],
            p.area,
            prob(p.probability.solid_angle),
            prob(p.probability.gauss_map),
            match p.probability.dynamic {
                Some(x) => format!("  {x:>8.4}"),
                None => String::new(),
            },
            p.com_height,
            p.stability_margin,
            p.min_tip_angle.to_degrees(),
            if p.marginal { "MARGINAL" } else { "" }
        );
    }
    if let Some(d) = dynamic {
        s.push('\n');
        s.push_str(&render_drop(&a.part.path, d));
    }
    if let Some(p) = &a.probabilities.perturbed {
        s.push_str(&render_perturbed(p));
    }
    s
}

/// The averages of `analyze --perturb-com`, per stable face.
fn render_perturbed(p: &PerturbedSummary) -> String {
    let mut s = String::new();
    for (name, outcome) in [("solid-angle", &p.solid_angle), ("Gauss-map", &p.gauss_map)] {
        match outcome {
            PerturbedOutcome::Computed(q) => {
                let shares: Vec<String> = q
                    .mean
                    .per_face
                    .iter()
                    .enumerate()
                    .filter(|(_, &x)| x > 0.0)
                    .map(|(f, x)| format!("face {f} {x:.4}"))
                    .collect();
                let _ = writeln!(
                    s,
                    "\n{name} probabilities over {} centres of mass drawn with σ = {} × the diagonal (seed {}, {} redrawn): {}; undecided {:.4}",
                    q.samples,
                    q.sigma,
                    q.seed,
                    q.rejected,
                    shares.join(", "),
                    q.mean.undecided
                );
            }
            PerturbedOutcome::Failed { error } => {
                let _ = writeln!(
                    s,
                    "\n{name} probabilities over perturbed centres of mass not computed: {error}"
                );
            }
        }
    }
    s
}

/// The Lemma's conditions and tables.
fn render_lemma(l: &LemmaReport) -> String {
    let mut s = String::new();
    let _ =
        writeln!(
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
    s
}

/// The Theorem's verdict, loop and paper plan.
fn render_theorem(t: &TheoremReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\nTheorem: {} ({} of the {} intervals of α_T give G_S(α_T) one loop with a unique \
         largest transitional angle; α_T is the jaw's turn before each tilt, relative to the \
         direction the Lemma's pushes leave it in)",
        if t.holds { "holds" } else { "does not hold" },
        t.alpha_t_intervals.len(),
        t.sweep_intervals,
    );
    if let Some(f) = &t.failed_condition {
        let (condition, reason) = f.describe();
        let _ = writeln!(
            s,
            "  the first condition that fails: {condition} ({reason})"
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
    s
}

/// The shortest plan's verdict and steps, or what the device can do without one.
fn render_plan_summary(p: &PlanDocument) -> String {
    let mut s = String::new();
    let r = &p.result;
    let _ = writeln!(
        s,
        "\nplan: {}",
        match (r.status, r.length) {
            (PlanStatus::Found, Some(l)) => format!(
                "found, {l} steps{}, verified: {}",
                if r.shortest { " (shortest)" } else { "" },
                if r.verified { "yes" } else { "no" }
            ),
            (PlanStatus::Found, None) => "found".into(),
            (PlanStatus::NotOrientable, _) => "none exists in this model".into(),
            (PlanStatus::BudgetExhausted, _) => "none found within the budget".into(),
            (PlanStatus::NoStablePose, _) => "the part has no stable pose".into(),
        }
    );
    if r.status == PlanStatus::Found {
        let _ = writeln!(
            s,
            "  {} (a push turns the jaw from its current direction, counter-clockwise seen \
             from above; a tilt turns the part about the edge along the jaw); final pose: \
             face {} with edge {} against the jaw",
            render_steps(&r.steps),
            r.final_state.map_or(0, |f| f.face.0),
            r.final_state.map_or(0, |f| f.edge.0),
        );
    }
    if let Some(d) = &r.dead_pair {
        s.push_str(&render_dead_pair(d));
    }
    if let Some(w) = &r.without_plan {
        s.push_str(&render_without_plan(w));
    }
    if r.status == PlanStatus::Found {
        s.push_str(&render_lift(p.lift.as_ref()));
        s.push_str(&render_kick(p.kick.as_ref()));
        s.push_str(&render_jaw_reach(p.jaw_reach.as_ref()));
        s.push_str(&render_jaw_contact(p.jaw_contact.as_ref()));
    }
    s
}

/// What the device can still do for a part without a plan ([`WithoutPlan`]): the partial plan's
/// final poses, the most probable single pose and the closed classes.
pub fn render_without_plan(w: &WithoutPlan) -> String {
    let mut s = String::new();
    let pose = |f: &FinalPose| {
        let edge = f
            .edge
            .map_or("no edge along the jaw (rolled)".to_string(), |e| {
                format!("edge {e} along the jaw")
            });
        let p = f
            .probability
            .map_or("probability unknown".to_string(), |p| {
                format!("probability {p:.3}")
            });
        format!("face {} with {edge}, {p}", f.face.0)
    };
    if let Some(pp) = &w.partial {
        let _ =
            writeln!(
            s,
            "partial plan: {} steps bring every pose into {} final pose{} ({}; no plan ends in \
             fewer than {}), replay {}",
            pp.steps.len(),
            pp.k,
            if pp.k == 1 { "" } else { "s" },
            if pp.fewest {
                "the fewest"
            } else {
                "not proven the fewest"
            },
            pp.k_lower_bound,
            if pp.verified { "confirms it" } else { "does NOT confirm it" }
        );
        for f in pp.finals.iter().take(10) {
            let _ = writeln!(s, "  {}", pose(f));
        }
        if pp.finals.len() > 10 {
            let _ = writeln!(s, "  … and {} more", pp.finals.len() - 10);
        }
        if let Some(u) = pp.undecided {
            let _ = writeln!(
                s,
                "  drops resting on no stable face (marginal or shallow faces): probability {u:.3}"
            );
        }
    }
    if let Some(m) = &w.most_probable {
        let _ = writeln!(
            s,
            "most probable single pose: {} after {} steps",
            pose(&m.final_pose),
            m.steps.len()
        );
    }
    if !w.closed_classes.is_empty() {
        let _ = writeln!(
            s,
            "closed classes (poses no action sequence leaves): {}",
            w.closed_classes.len()
        );
        for c in w.closed_classes.iter().take(5) {
            let faces: Vec<String> = c.faces.iter().map(|f| f.0.to_string()).collect();
            let _ = writeln!(
                s,
                "  faces {{{}}}: {} states, {} of them initial, probability {}{}",
                faces.join(", "),
                c.states,
                c.initial_states,
                c.probability
                    .map_or("unknown".into(), |p| format!("{p:.3}")),
                if c.no_decided_action {
                    "; no action of the device has a determinate effect on it"
                } else {
                    ""
                }
            );
        }
        if w.closed_classes.len() > 5 {
            let _ = writeln!(s, "  … and {} more", w.closed_classes.len() - 5);
        }
    }
    if let Some(n) = &w.note {
        let _ = writeln!(s, "note: {n}");
    }
    s
}

/// The human view of a drop run ([`crate::simulation::drop_distribution`]) of the part at `path`.
pub fn render_drop(path: &str, d: &DropDistribution) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{path}: {} simulated drops", d.trials);
    let _ = writeln!(
        s,
        "  physics: table friction {}, restitution {}, time step {:.5} s, at most {} s per trial \
         (the part scaled to a diagonal of 1 m; released {} diagonals above the table)",
        d.physics.table_friction,
        d.physics.restitution,
        d.physics.time_step,
        d.physics.max_time,
        d.drop.height
    );
    let _ = writeln!(
        s,
        "  came to rest: {} of {}; never at rest: {}{}",
        d.at_rest,
        d.trials,
        d.never_at_rest.count,
        d.median_rest_time
            .map(|t| format!("; median time to rest {t:.2} s"))
            .unwrap_or_default()
    );
    let _ = writeln!(
        s,
        "  face   dynamic (95% interval)       solid angle  Gauss map  model"
    );
    let pct = |p: Option<f64>| p.map_or("      -".to_string(), |p| format!("{:6.1}%", 100.0 * p));
    for f in &d.faces {
        let _ = writeln!(
            s,
            "  {:>4}   {:6.1}% ({:5.1}% – {:5.1}%)   {}      {}    {}",
            f.face.0,
            100.0 * f.dynamic.share,
            100.0 * f.dynamic.low,
            100.0 * f.dynamic.high,
            pct(f.solid_angle),
            pct(f.gauss_map),
            if f.stable { "stable" } else { "not stable" }
        );
    }
    if d.off_model.count > 0 {
        let _ = writeln!(
            s,
            "  {} rests ({:.1}%) on faces the quasi-static model does not call stable",
            d.off_model.count,
            100.0 * d.off_model.share
        );
    }
    let tv = &d.total_variation;
    let num = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
    let _ = writeln!(
        s,
        "  total variation to the solid-angle estimator {}, to the Gauss-map estimator {} \
         (sampling noise alone: about {:.3})",
        num(tv.solid_angle),
        num(tv.gauss_map),
        tv.noise_floor
    );
    s
}

/// A plan executed in the simulator ([`PlanSimulation`]): settings, success with its 95 % Wilson
/// interval, failures by cause, and the steps (counted from 1, the initial push first) where trials
/// first left the quasi-static prediction. Indented, for use under a heading.
pub fn render_simulation(s_: &PlanSimulation) -> String {
    let mut s = String::new();
    let set = &s_.settings;
    let _ = writeln!(
        s,
        "  {} trials from random drops; errors: angles within ±{:.2}°, centre of mass within {} \
         diagonals; jaw {} diagonals high, friction {}, driven at {} diagonals/s (a gripper's \
         jaws press with {} part weights); table friction {}, restitution {}",
        s_.trials,
        set.noise_angle.to_degrees(),
        set.noise_com,
        set.jaw.height,
        set.jaw.friction,
        set.jaw.speed,
        set.jaw.grip,
        s_.physics.table_friction,
        s_.physics.restitution
    );
    let _ = writeln!(
        s,
        "  success: {} of {} ({:.1}%, 95% interval {:.1}% – {:.1}%)",
        s_.success.count,
        s_.trials,
        100.0 * s_.success.share,
        100.0 * s_.success.low,
        100.0 * s_.success.high
    );
    for (kind, n) in &s_.failures {
        let what = crate::output::json_name(kind).replace('_', " ");
        let _ = writeln!(s, "  failed: {n} × {what}");
    }
    s.push_str(&render_push_topples(&s_.push_topples));
    let _ = writeln!(
        s,
        "  drift along the jaw (the centre of mass from the jaw's centre line, largest per trial \
         over its pushes and squeezes): median {:.3}, largest {:.3} diagonals (trial {}); a jaw \
         narrower than twice this lets the part slide off",
        s_.drift.median, s_.drift.max, s_.drift.trial
    );
    let diverged: Vec<String> = s_
        .diverged_at_step
        .iter()
        .enumerate()
        .filter(|(_, &n)| n > 0)
        .map(|(i, n)| format!("step {} ({n})", i + 1))
        .collect();
    if !diverged.is_empty() {
        let _ = writeln!(
            s,
            "  first step whose simulated outcome differs from the quasi-static prediction: {}",
            diverged.join(", ")
        );
    }
    s.push_str(&render_divergences(s_));
    s
}

/// The jaw's width against the plan's reach and the simulated drift: one line, widths in part
/// diagonals, empty without a reach.
pub fn render_jaw_sizing(reach: Option<&JawReach>, drift: &Drift) -> String {
    let Some(r) = reach else {
        return String::new();
    };
    let throughout = r.needed + 2.0 * drift.max;
    let verdict = if r.width < 2.0 * drift.max {
        "narrower than twice the largest drift: the part slid off it or may"
    } else if r.width < throughout {
        "wide enough to keep the centre of mass on it, not to reach every point throughout"
    } else {
        "wide enough for both"
    };
    format!(
        "  jaw width: the device's {:.3} diagonals; the pushes reach every point the model \
         touches where they start at {:.3} and, with the largest drift simulated here, throughout \
         at {:.3}; the centre of mass stayed within the middle {:.3} of the jaw: the device's jaw is \
         {verdict}\n",
        r.width,
        r.needed,
        throughout,
        2.0 * drift.max
    )
}

/// The trials a push toppled against the impact rule ([`PushTopples`]): one line, empty when no
/// push toppled the part.
fn render_push_topples(t: &PushTopples) -> String {
    if t.trials == 0 {
        return String::new();
    }
    let clear: Vec<String> = t
        .clear
        .iter()
        .map(|c| {
            format!(
                "{} from face {} (kick speed {:.3})",
                c.trials, c.face.0, c.kick_speed
            )
        })
        .collect();
    let clear = if clear.is_empty() {
        "none".to_string()
    } else {
        clear.join(", ")
    };
    format!(
        "  toppled during a push: {} trials, {} from faces whose kick speed is below the jaw's \
         (the impact the plan's kick warns of); from faces the impact rule calls clear: {clear}\n",
        t.trials, t.kick_exceeded
    )
}

/// Most divergence kinds listed by [`render_divergences`].
const DIVERGENCES_LISTED: usize = 5;

/// The quasi-static prediction next to the simulated outcome where failed trials first left the
/// model, grouped by step, face before it, prediction and outcome, most frequent first, with the
/// range of the jaw's direction the step commanded (degrees, in that face's table frame: after a
/// push's turn, its error included).
fn render_divergences(s_: &PlanSimulation) -> String {
    type Outcome = (FaceId, Option<EdgeId>);
    type Key = (usize, FaceId, Option<Outcome>, Outcome);
    let mut kinds: Vec<(Key, usize, f64, f64)> = Vec::new();
    for d in s_.failed_trials.iter().filter_map(|t| t.diverged) {
        let key = (d.step, d.before.0, d.predicted, d.simulated);
        let jaw = d.before.1.to_degrees();
        match kinds.iter_mut().find(|k| k.0 == key) {
            Some(k) => {
                k.1 += 1;
                k.2 = k.2.min(jaw);
                k.3 = k.3.max(jaw);
            }
            None => kinds.push((key, 1, jaw, jaw)),
        }
    }
    kinds.sort_by_key(|k| (std::cmp::Reverse(k.1), k.0 .0));
    let pose = |(f, e): Outcome| match e {
        Some(e) => format!("face {} edge {e}", f.0),
        None => format!("face {} with no edge along the jaw", f.0),
    };
    let mut s = String::new();
    for ((step, from, predicted, simulated), n, lo, hi) in kinds.iter().take(DIVERGENCES_LISTED) {
        let _ = writeln!(
            s,
            "    step {} from face {} with the jaw at {lo:.2}°–{hi:.2}°: predicted {}, simulated {} \
             ({n} trials)",
            step + 1,
            from.0,
            predicted.map_or_else(|| "no decided outcome".to_string(), pose),
            pose(*simulated)
        );
    }
    if kinds.len() > DIVERGENCES_LISTED {
        let _ = writeln!(
            s,
            "    … and {} other kinds (the JSON lists every failed trial)",
            kinds.len() - DIVERGENCES_LISTED
        );
    }
    s
}

/// A plan's steps on one line: `N steps: push 12.00°, tilt 40.00°, …` (angles in degrees).
pub fn render_steps(steps: &[Step]) -> String {
    let listed: Vec<String> = steps
        .iter()
        .map(|p| {
            let kind = match p.action {
                StepKind::Push => "push",
                StepKind::Tilt => "tilt",
                StepKind::Squeeze => "squeeze",
            };
            format!("{kind} {:.2}°", p.angle.to_degrees())
        })
        .collect();
    format!("{} steps: {}", steps.len(), listed.join(", "))
}

/// The margins of a plan: each error kind alone, then all at once (degrees; lengths in `units`).
pub fn render_margin(margin: &PlanMargin, units: &str) -> String {
    match margin {
        PlanMargin::Computed(m) => render_margins(m, units),
        PlanMargin::Failed { reason, .. } => format!("margin: not computed ({reason})\n"),
    }
}

/// The margins of [`render_margin`] when they were computed.
pub fn render_margins(m: &Margin, units: &str) -> String {
    let mut s = String::new();
    let deg = |x: Option<f64>| x.map_or("not limited".into(), |x| format!("±{x:.3} °"));
    let sep = m.separate.as_ref();
    let _ = writeln!(
        s,
        "margin, each error alone: jaw turns {}, tilts {}, centre of mass {}",
        deg(sep.and_then(|p| p.jaw_deg)),
        deg(sep.and_then(|p| p.tilt_deg)),
        sep.and_then(|p| p.com)
            .map_or("not limited".into(), |x| format!(
                "{x:.4} {units} ({:.2e} of the diagonal)",
                sep.and_then(|p| p.com_rel).unwrap_or(0.0)
            )),
    );
    let v = &m.margin;
    let fixed = |x: Option<f64>, digits: usize| x.map_or("-".into(), |x| format!("{x:.digits$}"));
    let _ = writeln!(
        s,
        "margin, all errors at once: jaw turns ±{} °, tilts ±{} °, centre of mass {} {units} ({})",
        fixed(v.angle_deg, 3),
        fixed(v.tilt_deg, 3),
        fixed(v.com, 4),
        v.status.as_str()
    );
    if let Some(d) = v.vertex {
        let _ = writeln!(
            s,
            "        every resting-polygon vertex may move {d:.4} {units} in its face plane"
        );
    }
    s
}

/// The pair of initial states that proves no plan exists, and what each kind of action does to
/// it ([`DeadPair`]): one line per kind.
pub fn render_dead_pair(d: &DeadPair) -> String {
    let state = |p: &crate::plan::PairState| match p.edge {
        Some(e) => format!("face {} with edge {e} along the jaw", p.face.0),
        None => format!("face {} rolled (no edge along the jaw)", p.face.0),
    };
    let mut s = format!(
        "why no action sequence brings {} and {} together, from the pair itself:\n",
        state(&d.states[0]),
        state(&d.states[1])
    );
    for a in &d.actions {
        let kind = match a.kind {
            StepKind::Push => "pushes",
            StepKind::Tilt => "tilts",
            StepKind::Squeeze => "squeezes",
        };
        let range = a.range.to_degrees();
        let decided = a.decided.to_degrees().min(range);
        let _ = writeln!(
            s,
            "  {kind}: {} intervals over {decided:.1}° of the {range:.1}° the device can command \
             have one effect on both: {} keep them apart{}; the other {:.1}° are undecided on one \
             of them or both (within the device's accuracy, the jaw friction's band or the \
             tolerances of a critical value, a landing the tolerances may change, or a push that \
             lifts the part)",
            a.intervals,
            a.apart,
            if a.no_goal > 0 {
                format!(", {} bring them into one state that is no goal", a.no_goal)
            } else {
                String::new()
            },
            range - decided
        );
    }
    s
}

/// What each nearby device does for a part without a plan ([`NearbyDevice`]): a heading and one
/// line per change; nothing for an empty list.
pub fn render_nearby(devices: &[NearbyDevice]) -> String {
    if devices.is_empty() {
        return String::new();
    }
    let mut s = String::from("\nnearby devices (one setting changed, every other as given):\n");
    for d in devices {
        let what = match (d.status, d.length) {
            (PlanStatus::Found, Some(l)) if d.verified => format!(
                "orients it: {l} steps{}{}",
                if d.shortest { " (shortest)" } else { "" },
                if d.goal == crate::plan::Goal::UniqueUpToSymmetry {
                    ", up to symmetry"
                } else {
                    ""
                }
            ),
            (PlanStatus::Found, _) => "a plan its replay does not confirm".to_string(),
            (PlanStatus::NotOrientable, _) => match d.partial_k {
                Some(k) => format!("no plan; a partial plan into {k} final poses"),
                None if d.initial_lift => "no plan: the initial push still lifts the part".into(),
                None => "no plan".to_string(),
            },
            (PlanStatus::BudgetExhausted, _) => "none found within the budget".to_string(),
            (PlanStatus::NoStablePose, _) => "no stable pose".to_string(),
        };
        let _ = writeln!(s, "  {}: {what}", d.change.describe());
    }
    s
}

/// Whether the plan's pushes slide the part (the model's assumption) or may lift it
/// ([`crate::lift`]): one line.
pub fn render_lift(lift: Option<&PlanLift>) -> String {
    match lift {
        None => {
            "pushes: the jaw meets the part on the table in every push, which slides it on any \
                 table\n"
                .to_string()
        }
        Some(l) => format!(
            "pushes slide the part only on a table with friction below {:.3}: above it the jaw \
             lifts the part over its far edge at step {} (face {}, {} against the jaw, where \
             the jaw meets the part above the table)\n",
            l.friction,
            l.step + 1,
            l.face.0,
            l.contact()
        ),
    }
}

/// The plan's push most easily tipped by the jaw's impact ([`crate::impact`]): one line, speeds
/// in diagonals per second of the part scaled to a 1 m diagonal.
pub fn render_kick(kick: Option<&PlanKick>) -> String {
    let Some(k) = kick else {
        return String::new();
    };
    let verdict = if k.exceeded {
        "the device's jaw is faster, so that push may tip the part over (a slower jaw, or the \
         simulator, tells)"
            .to_string()
    } else if k.fragile {
        format!(
            "the device's jaw is slower, but a part within its tolerances may have a push clear \
             of its impact only below {:.3}, so the verdict is fragile: that push may tip it over",
            k.speed_at_tolerance
        )
    } else {
        "the device's jaw is slower, so the pushes' impacts are clear of tipping the part, also \
         within the part's tolerances"
            .to_string()
    };
    format!(
        "jaw impact: pushes are clear of their impact below a jaw speed of {:.3} diagonals/s \
         (step {}, face {}; the device's jaw: {:.3}; speeds of the part scaled to a 1 m \
         diagonal): {verdict}\n",
        k.speed,
        k.step + 1,
        k.face.0,
        k.jaw_speed
    )
}

/// Whether the device's jaw is wide enough for the model's pushes and squeezes of the plan
/// ([`crate::reach`]): one line, widths in part diagonals.
pub fn render_jaw_reach(reach: Option<&JawReach>) -> String {
    let Some(r) = reach else {
        return String::new();
    };
    let verdict = if r.narrow {
        "the device's jaw is narrower, so met centred on the centre of mass it may miss points \
         the model touches and push a corner instead, which the model does not describe (the \
         simulator tells)"
            .to_string()
    } else if r.fragile {
        format!(
            "the device's jaw is wide enough for the part as drawn, but a part within its \
             tolerances needs {:.3}, so the verdict is fragile",
            r.needed_at_tolerance
        )
    } else {
        "the device's jaw is wider, also for every part within its tolerances (the model does not \
         bound the part's drift along the jaw while it turns)"
            .to_string()
    };
    format!(
        "jaw reach: the pushes and squeezes reach every point the model touches with a jaw at \
         least {:.3} diagonals wide, met centred on the centre of mass (step {}, face {}; the \
         device's jaw: {:.3}): {verdict}\n",
        r.needed,
        r.step + 1,
        r.face.0,
        r.width
    )
}

/// Whether the jaw meets the part only at the pushed edges (the model's assumption) and whether
/// its pushes end as the model says ([`crate::lift::plan_jaw_contact`]): one line, lengths in part
/// units.
pub fn render_jaw_contact(contact: Option<&JawContact>) -> String {
    let Some(c) = contact else {
        return String::new();
    };
    let reach = if c.beyond_tolerance {
        format!(
            "the jaw meets the part up to {:.4} beyond a flush edge (step {}, face {}, edge {}), \
             outside the resting face",
            c.overhang,
            c.step + 1,
            c.face.0,
            c.edge
        )
    } else {
        "the jaw meets the part at the flush edge in every push".to_string()
    };
    match c.first_disagreement {
        Some(d) => format!(
            "jaw contact: {reach}; {} of {} pushes end otherwise for the jaw's footprint at the \
             numerical tolerance than for the model, which pushes it reduced at the part \
             tolerance, the first at step {} on face {} (the simulator is the check)\n",
            c.disagree,
            c.pushes,
            d.step + 1,
            d.face.0
        ),
        None => format!(
            "jaw contact: {reach}; every push ends for the jaw's footprint as in the model ({} \
             checked)\n",
            c.pushes
        ),
    }
}

/// The physical tolerances and the device an output was computed at, in two lines (`analyze`,
/// `plan`): what a reviewer needs to know the verdict holds for.
pub fn render_tolerances(t: &ToleranceInfo, units: &str) -> String {
    let d = &t.device;
    format!(
        "tolerances part surface ±{:.4e}, centre of mass within {:.4e} ({units})\n\
         device    jaw turns ±{:.3}°, tilts ±{:.3}° up to {:.1}° ({} tilt), jaw friction {}, jaw \
         {} diagonals high and {} wide, driven at {} diagonals/s, table friction {}, landings \
         after a tilt turned by up to {:.3}°\n",
        t.part.surface,
        t.part.com,
        d.jaw_accuracy.to_degrees(),
        d.tilt_accuracy.to_degrees(),
        d.max_tilt.to_degrees(),
        d.tilt_model.name(),
        d.jaw_friction,
        d.jaw_height,
        d.jaw_width,
        d.jaw_speed,
        d.table_friction,
        d.release_yaw.to_degrees(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::Device;
    use crate::simulation::{
        Divergence, Drift, ExecuteSettings, FailureKind, PhysicsSettings, Share, TrialOutcome,
    };

    fn failed(trial: usize, step: usize, jaw: f64, simulated: Option<usize>) -> TrialOutcome {
        TrialOutcome {
            trial,
            success: false,
            failure: Some(FailureKind::WrongFace),
            failed_step: None,
            toppled_from: None,
            diverged: Some(Divergence {
                step,
                predicted: Some((FaceId(3), Some(EdgeId(2)))),
                simulated: (FaceId(3), simulated.map(EdgeId)),
                before: (FaceId(3), jaw),
            }),
            ended: Some((FaceId(4), Some(EdgeId(3)))),
            drift: 0.0,
            steps: Vec::new(),
        }
    }

    #[test]
    fn divergences_are_listed_by_kind_most_frequent_first_with_the_jaw_s_range() {
        let sim = PlanSimulation {
            physics: PhysicsSettings::default(),
            settings: ExecuteSettings::for_device(4, &Device::default()),
            trials: 4,
            success: Share::new(1, 4),
            failures: vec![(FailureKind::WrongFace, 3)],
            diverged_at_step: vec![0, 0, 3],
            push_topples: PushTopples {
                trials: 0,
                kick_exceeded: 0,
                clear: Vec::new(),
            },
            drift: Drift {
                median: 0.0,
                max: 0.0,
                trial: 0,
            },
            failed_trials: vec![
                failed(0, 2, 0.93, Some(1)),
                failed(1, 2, 0.94, None),
                failed(2, 2, 0.95, Some(1)),
            ],
        };
        let text = render_simulation(&sim);
        let lines: Vec<&str> = text.lines().filter(|l| l.contains("predicted")).collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(
            lines[0].contains("step 3 from face 3 with the jaw at 53.29°–54.43°")
                && lines[0].contains("predicted face 3 edge 2, simulated face 3 edge 1 (2 trials)"),
            "{text}"
        );
        assert!(
            lines[1].contains("simulated face 3 with no edge along the jaw (1 trials)"),
            "{text}"
        );
    }
}
