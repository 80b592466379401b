//! The conic layer: robust counterparts of linearised plan constraints, solved with Clarabel
//! (Goulart & Chen, *Clarabel: an interior-point solver for conic programs with quadratic
//! objectives*, 2024; the `clarabel` crate).
//!
//! # Problem
//! Each [`RobustRow`] j is a linearised condition that must stay strictly positive:
//!
//! ```text
//!   c_j + σ_j δ_{i(j)} + Σ_k b_jk e_k + Σ_k τ_jk η_k + g_j·Δc  > 0
//! ```
//!
//! for jaw errors |e_k| ≤ t·w_α, tilt errors |η_k| ≤ t·w_θ, a centre-of-mass shift
//! ‖Δc‖ ≤ t·w_ρ and (optionally) in-plane displacements of the resting polygons' vertices by at
//! most t·w_δ each, which enter as the linear worst case t·w_δ·v_j; where δ_i is the (optional) deviation of step i's nominal angle. Its robust
//! counterpart (the worst case over the box and the ball) is
//!
//! ```text
//!   c_j + σ_j δ_{i(j)} − t·(‖b_j‖₁ w_α + ‖τ_j‖₁ w_θ + v_j w_δ) − s_j ≥ 0,   (s_j, t·w_ρ·g_j) ∈ SOC₄
//! ```
//!
//! the second-order cone stating s_j ≥ t·w_ρ·‖g_j‖₂ (the support function of the ball). With
//! [`BallForm::Linear`] (the default) the same bound is written directly as the linear term
//! t·w_ρ·‖g_j‖₂ (the two are equal; the test suite checks it), and the problem is an LP. We maximise t ≥ 0 (capped at `max_scale`), with the
//! deviations fixed to 0 (a `ZeroConeT` block: the margin of the plan as given) or free (the
//! re-centred plan).
//!
//! In Clarabel's standard form — minimise ½xᵀPx + qᵀx subject to Ax + s = b, s ∈ K — the variables
//! are x = [δ_0 … δ_{N−1}, t, s_1 … s_M], P = 0, q = −e_t, and K is a zero cone (fixed
//! deviations), a non-negative cone (the rows, t ≥ 0, t ≤ max_scale) and one SOC₄ per row with a
//! non-zero gradient.
//!
//! **Pruning (exact).** Rows on the same deviation with the same sign are reduced to their Pareto
//! front in (c_j ascending, k_j descending), k_j the total worst-case coefficient of t: a row with a
//! larger constant and a smaller k is implied by another. Rows without a deviation only say
//! t ≤ c_j / k_j, so only the smallest ratio is kept. The solution is unchanged; the solver sees a
//! few rows per step.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverJSONReadWrite, SolverStatus, SupportedConeT, ZeroConeT,
};
use nalgebra::Vector3;
use serde::{Serialize, Serializer};

use super::error::MarginError;

/// One linearised condition (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct RobustRow {
    /// The deviation variable it involves, with its sign σ (±1).
    pub angle: Option<(usize, f64)>,
    /// Nominal value c_j (radians, or lengths for distance rows).
    pub constant: f64,
    /// ‖b_j‖₁: sum of |coefficients| of the jaw-rotation errors.
    pub push_l1: f64,
    /// ‖τ_j‖₁: sum of |coefficients| of the tilt errors.
    pub tilt_l1: f64,
    /// g_j: gradient with respect to the centre-of-mass shift (part frame).
    pub com: Vector3<f64>,
    /// v_j: worst-case change per unit displacement of the resting polygons' vertices
    /// ([`super::Linear::vertex`]).
    pub vertex: f64,
    /// What the row keeps (for the `binding` report).
    pub label: String,
}

/// Per-kind unit weights of the error set, in absolute units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// w_α, radians.
    pub alpha: f64,
    /// w_θ, radians.
    pub theta: f64,
    /// w_ρ, part length units.
    pub com: f64,
    /// w_δ, part length units (vertex displacement of the resting polygons).
    pub vertex: f64,
}

impl RobustRow {
    /// k_j: the coefficient of t in the robust counterpart.
    pub fn worst_case(&self, w: &Weights) -> f64 {
        self.push_l1 * w.alpha
            + self.tilt_l1 * w.theta
            + self.vertex * w.vertex
            + w.com * self.com.norm()
    }

    /// The robust slack at deviations `delta` and scale `t`.
    pub fn robust_slack(&self, delta: &[f64], t: f64, w: &Weights) -> f64 {
        let d = self.angle.map_or(0.0, |(i, s)| s * delta[i]);
        self.constant + d - t * self.worst_case(w)
    }
}

/// How the centre-of-mass ball enters the problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BallForm {
    /// One second-order cone per row: the textbook robust counterpart, kept to cross-check the
    /// linear form.
    SecondOrderCone,
    /// The equivalent linear term t·w_ρ·‖g‖ (default): the ball's support function is known in
    /// closed form, so the problem is an LP and solves about 4× faster (`benches/margin.rs`).
    Linear,
}

/// Whether the nominal angles may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngleMode {
    /// Deviations fixed to zero: the margin of the plan as given.
    Fixed,
    /// Deviations free: the re-centred plan with the best margin.
    Free,
}

/// Solver settings (Clarabel's, validated by Clarabel's settings builder).
///
/// | field | default | meaning |
/// |---|---|---|
/// | `max_iter` | 100 | interior-point iterations (Clarabel's default 200; these problems take ~10) |
/// | `time_limit` | 1 s | wall time per solve |
/// | `tol_gap_abs`, `tol_gap_rel` | 1e-8 | duality-gap tolerances (Clarabel's defaults) |
/// | `tol_feas` | 1e-8 | feasibility tolerance (Clarabel's default) |
/// | `max_scale` | 1e6 | cap on t: a plan whose conditions do not involve the weighted errors is unlimited |
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolverOptions {
    /// Iteration limit.
    pub max_iter: u32,
    /// Time limit, seconds.
    pub time_limit: f64,
    /// Absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Feasibility tolerance.
    pub tol_feas: f64,
    /// Upper bound on the scale t.
    pub max_scale: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_iter: 100,
            time_limit: 1.0,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            max_scale: 1e6,
        }
    }
}

/// How a margin solve ended (Clarabel's status, interpreted).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MarginStatus {
    /// Solved to the requested accuracy.
    Solved,
    /// Solved to Clarabel's reduced accuracy: the numbers are reported, flagged.
    AlmostSolved,
    /// The problem is infeasible: the plan has no margin (some condition already fails, or
    /// cannot hold with errors of any size), or the nominal plan does not orient the part.
    NoMargin,
    /// The scale reached `max_scale`: no weighted error kind affects the plan.
    Unlimited,
    /// Any other solver outcome (iteration or time limit, numerical trouble), by name.
    Other(String),
}

impl MarginStatus {
    /// The status as reported in JSON: `solved`, `almost_solved`, `no_margin`, `unlimited`, or
    /// the solver's status name (e.g. `max_iterations`).
    pub fn as_str(&self) -> &str {
        match self {
            MarginStatus::Solved => "solved",
            MarginStatus::AlmostSolved => "almost_solved",
            MarginStatus::NoMargin => "no_margin",
            MarginStatus::Unlimited => "unlimited",
            MarginStatus::Other(s) => s,
        }
    }

    /// Whether the numbers of the solution are meaningful.
    pub fn has_solution(&self) -> bool {
        matches!(
            self,
            MarginStatus::Solved | MarginStatus::AlmostSolved | MarginStatus::Unlimited
        )
    }
}

impl Serialize for MarginStatus {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

fn snake(status: SolverStatus) -> String {
    let name = format!("{status:?}");
    let mut out = String::new();
    for (i, ch) in name.chars().enumerate() {
        if ch.is_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.extend(ch.to_lowercase());
        } else {
            out.push(ch);
        }
    }
    out
}

/// Interprets Clarabel's status (see [`MarginStatus`]).
pub fn interpret(status: SolverStatus) -> MarginStatus {
    match status {
        SolverStatus::Solved => MarginStatus::Solved,
        SolverStatus::AlmostSolved => MarginStatus::AlmostSolved,
        SolverStatus::PrimalInfeasible
        | SolverStatus::DualInfeasible
        | SolverStatus::AlmostPrimalInfeasible
        | SolverStatus::AlmostDualInfeasible => MarginStatus::NoMargin,
        other => MarginStatus::Other(snake(other)),
    }
}

/// What one solve returned.
#[derive(Debug, Clone, PartialEq)]
pub struct LpSolution {
    /// The interpreted status.
    pub status: MarginStatus,
    /// Clarabel's own status.
    pub solver_status: SolverStatus,
    /// The scale t (when the status has a solution).
    pub scale: Option<f64>,
    /// The deviations δ (zeros for [`AngleMode::Fixed`]).
    pub deltas: Vec<f64>,
    /// Label of the row with the smallest robust slack at the solution.
    pub binding: Option<String>,
    /// Rows after pruning.
    pub rows: usize,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Where the problem was written, when it was not solved and a dump directory was given.
    pub dump: Option<PathBuf>,
}

/// Reduces `rows` exactly (see the module doc).
pub fn prune(rows: &[RobustRow], w: &Weights) -> Vec<RobustRow> {
    let mut groups: BTreeMap<(usize, bool), Vec<(&RobustRow, f64)>> = BTreeMap::new();
    let mut ratio: Option<(&RobustRow, f64)> = None;
    let mut violated: Option<&RobustRow> = None;
    for r in rows {
        let k = r.worst_case(w);
        match r.angle {
            Some((i, s)) => groups.entry((i, s > 0.0)).or_default().push((r, k)),
            None if k > 0.0 => {
                let q = r.constant / k;
                if ratio.is_none_or(|(_, best)| q < best) {
                    ratio = Some((r, q));
                }
            }
            None => {
                if r.constant < 0.0 && violated.is_none_or(|v| r.constant < v.constant) {
                    violated = Some(r);
                }
            }
        }
    }
    let mut out: Vec<RobustRow> = Vec::new();
    out.extend(violated.cloned());
    out.extend(ratio.map(|(r, _)| r.clone()));
    for (_, mut g) in groups {
        g.sort_by(|a, b| {
            a.0.constant
                .total_cmp(&b.0.constant)
                .then(b.1.total_cmp(&a.1))
        });
        let mut best_k = f64::NEG_INFINITY;
        for (r, k) in g {
            if k > best_k {
                best_k = k;
                out.push(r.clone());
            }
        }
    }
    out
}

/// Builds and solves the problem of the module doc.
///
/// Arguments: the number of deviation variables, the rows, the weights, fixed or free angles,
/// the ball's form, the solver settings, and an optional (directory, file stem) where the
/// problem is written in Clarabel's JSON format (P, q, A, b, cones, settings; reload with
/// `DefaultSolver::load_from_file`) when the solve does not end `Solved`.
///
/// Complexity: O(rows · log rows) pruning plus one interior-point solve of a problem with a few
/// rows per step.
pub fn solve(
    n_vars: usize,
    rows: &[RobustRow],
    w: &Weights,
    mode: AngleMode,
    form: BallForm,
    settings: &SolverOptions,
    dump: Option<(&Path, &str)>,
) -> Result<LpSolution, MarginError> {
    let rows = prune(rows, w);
    let t_col = n_vars;
    let socs: Vec<usize> = match form {
        BallForm::SecondOrderCone => (0..rows.len())
            .filter(|&j| w.com > 0.0 && rows[j].com.norm() > 0.0)
            .collect(),
        BallForm::Linear => Vec::new(),
    };
    let n = n_vars + 1 + socs.len();
    let mut s_col = vec![None; rows.len()];
    for (k, &j) in socs.iter().enumerate() {
        s_col[j] = Some(n_vars + 1 + k);
    }
    // Triplets (row, col, value) of A, and b.
    let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut push = |cols: &[(usize, f64)], rhs: f64, b: &mut Vec<f64>| {
        let r = b.len();
        for &(c, v) in cols {
            if v != 0.0 {
                ii.push(r);
                jj.push(c);
                vv.push(v);
            }
        }
        b.push(rhs);
    };
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    if mode == AngleMode::Fixed && n_vars > 0 {
        for i in 0..n_vars {
            push(&[(i, 1.0)], 0.0, &mut b);
        }
        cones.push(ZeroConeT(n_vars));
    }
    // Rows: −σδ + k_box·t + s_j ≤ c_j (k_box includes the linear ball term when not a cone).
    for (j, r) in rows.iter().enumerate() {
        let k_box = r.push_l1 * w.alpha
            + r.tilt_l1 * w.theta
            + r.vertex * w.vertex
            + if s_col[j].is_none() {
                w.com * r.com.norm()
            } else {
                0.0
            };
        let mut cols = vec![(t_col, k_box)];
        if let Some((i, s)) = r.angle {
            cols.push((i, -s));
        }
        if let Some(c) = s_col[j] {
            cols.push((c, 1.0));
        }
        push(&cols, r.constant, &mut b);
    }
    push(&[(t_col, -1.0)], 0.0, &mut b);
    push(&[(t_col, 1.0)], settings.max_scale, &mut b);
    cones.push(NonnegativeConeT(rows.len() + 2));
    for &j in &socs {
        let c = s_col[j].expect("every cone row has its variable");
        push(&[(c, -1.0)], 0.0, &mut b);
        for k in 0..3 {
            push(&[(t_col, -w.com * rows[j].com[k])], 0.0, &mut b);
        }
        cones.push(SecondOrderConeT(4));
    }
    let m = b.len();
    let a = CscMatrix::new_from_triplets(m, n, ii, jj, vv);
    let p = CscMatrix::<f64>::zeros((n, n));
    let mut q = vec![0.0; n];
    q[t_col] = -1.0;
    let clarabel_settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(settings.max_iter)
        .time_limit(settings.time_limit)
        .tol_gap_abs(settings.tol_gap_abs)
        .tol_gap_rel(settings.tol_gap_rel)
        .tol_feas(settings.tol_feas)
        .build()
        .map_err(|e| MarginError::Solver {
            detail: format!("{e:?}"),
        })?;
    let mut solver =
        DefaultSolver::new(&p, &q, &a, &b, &cones, clarabel_settings).map_err(|e| {
            MarginError::Solver {
                detail: e.to_string(),
            }
        })?;
    solver.solve();
    let sol = &solver.solution;
    let mut status = interpret(sol.status);
    let dump_path = match dump {
        Some((dir, stem)) if sol.status != SolverStatus::Solved => {
            let path = dir.join(format!("{stem}-{:016x}.json", fingerprint(&b, &a)));
            let mut file = File::create(&path).map_err(|source| MarginError::Dump {
                path: path.clone(),
                source,
            })?;
            solver
                .save_to_file(&mut file)
                .map_err(|source| MarginError::Dump {
                    path: path.clone(),
                    source,
                })?;
            Some(path)
        }
        _ => None,
    };
    let sol = &solver.solution;
    let (scale, deltas, binding) = if status.has_solution() {
        let t = sol.x[t_col].max(0.0);
        if t >= settings.max_scale * (1.0 - settings.tol_gap_rel.sqrt()) {
            status = MarginStatus::Unlimited;
        }
        let deltas = match mode {
            AngleMode::Fixed => vec![0.0; n_vars],
            AngleMode::Free => sol.x[..n_vars].to_vec(),
        };
        let binding = rows
            .iter()
            .map(|r| (r.robust_slack(&deltas, t, w), r))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, r)| r.label.clone());
        (Some(t), deltas, binding)
    } else {
        (None, vec![0.0; n_vars], None)
    };
    Ok(LpSolution {
        status,
        solver_status: sol.status,
        scale,
        deltas,
        binding,
        rows: rows.len(),
        iterations: sol.iterations,
        dump: dump_path,
    })
}

/// FNV-1a over the problem's numbers: a stable file name for a dump.
fn fingerprint(b: &[f64], a: &CscMatrix<f64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for byte in x.to_le_bytes() {
            h ^= byte as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for v in b.iter().chain(a.nzval.iter()) {
        eat(v.to_bits());
    }
    for &r in &a.rowval {
        eat(r as u64);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(angle: Option<(usize, f64)>, constant: f64, push_l1: f64, com: [f64; 3]) -> RobustRow {
        RobustRow {
            angle,
            constant,
            push_l1,
            tilt_l1: 0.0,
            com: Vector3::from(com),
            vertex: 0.0,
            label: format!("{constant}"),
        }
    }

    const W: Weights = Weights {
        alpha: 1.0,
        theta: 1.0,
        com: 1.0,
        vertex: 0.0,
    };

    #[test]
    fn fixed_margin_is_the_smallest_ratio() {
        // Rows 0.3 − 2t and 0.4 − (2 + 0.5)t on one angle, and 0.2 − ‖(0.3, 0.4, 0)‖t = 0.2 − 0.5t
        // without: the ratios are 0.15, 0.16, 0.4 → t = 0.15.
        let rows = [
            row(Some((0, 1.0)), 0.3, 2.0, [0.0; 3]),
            row(Some((0, -1.0)), 0.4, 2.0, [0.5, 0.0, 0.0]),
            row(None, 0.2, 0.0, [0.3, 0.4, 0.0]),
        ];
        for form in [BallForm::SecondOrderCone, BallForm::Linear] {
            let s = solve(
                1,
                &rows,
                &W,
                AngleMode::Fixed,
                form,
                &SolverOptions::default(),
                None,
            )
            .unwrap();
            assert_eq!(s.status, MarginStatus::Solved);
            assert!(
                (s.scale.unwrap() - 0.15).abs() < 1e-6,
                "{form:?}: {:?}",
                s.scale
            );
            assert_eq!(s.binding.as_deref(), Some("0.3"));
        }
    }

    #[test]
    fn free_angle_recentres_between_its_two_rows() {
        // 0.3 + δ ≥ 2t and 0.4 − δ ≥ 2.5t: best t where both bind: 0.7 = 4.5t → t = 0.7/4.5,
        // δ = 2t − 0.3. The structural row 0.2 − 0.5t allows t ≤ 0.4 (slack).
        let rows = [
            row(Some((0, 1.0)), 0.3, 2.0, [0.0; 3]),
            row(Some((0, -1.0)), 0.4, 2.0, [0.5, 0.0, 0.0]),
            row(None, 0.2, 0.0, [0.3, 0.4, 0.0]),
        ];
        let s = solve(
            1,
            &rows,
            &W,
            AngleMode::Free,
            BallForm::SecondOrderCone,
            &SolverOptions::default(),
            None,
        )
        .unwrap();
        let t = 0.7 / 4.5;
        assert!((s.scale.unwrap() - t).abs() < 1e-6);
        assert!((s.deltas[0] - (2.0 * t - 0.3)).abs() < 1e-6);
    }

    #[test]
    fn a_violated_row_is_no_margin_and_is_dumped() {
        let rows = [
            row(Some((0, 1.0)), 0.3, 2.0, [0.0; 3]),
            RobustRow {
                tilt_l1: 0.0,
                ..row(Some((0, -1.0)), -0.1, 0.0, [0.0; 3])
            },
        ];
        let dir = std::env::temp_dir().join(format!("sensorless-margin-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let s = solve(
            1,
            &rows,
            &W,
            AngleMode::Fixed,
            BallForm::SecondOrderCone,
            &SolverOptions::default(),
            Some((&dir, "test")),
        )
        .unwrap();
        assert_eq!(s.status, MarginStatus::NoMargin);
        assert_eq!(s.solver_status, SolverStatus::PrimalInfeasible);
        assert!(s.scale.is_none());
        let path = s.dump.expect("a failing problem is written");
        let mut f = File::open(&path).unwrap();
        let mut again = DefaultSolver::<f64>::load_from_file(&mut f, None).unwrap();
        again.solve();
        assert_eq!(again.solution.status, SolverStatus::PrimalInfeasible);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn rows_without_weighted_errors_are_unlimited() {
        let rows = [row(Some((0, 1.0)), 0.3, 2.0, [0.0; 3])];
        let w = Weights {
            alpha: 0.0,
            theta: 1.0,
            com: 1.0,
            vertex: 0.0,
        };
        let s = solve(
            1,
            &rows,
            &w,
            AngleMode::Fixed,
            BallForm::Linear,
            &SolverOptions::default(),
            None,
        )
        .unwrap();
        assert_eq!(s.status, MarginStatus::Unlimited);
    }

    #[test]
    fn status_names_are_snake_case() {
        assert_eq!(
            interpret(SolverStatus::MaxIterations).as_str(),
            "max_iterations"
        );
        assert_eq!(
            interpret(SolverStatus::DualInfeasible),
            MarginStatus::NoMargin
        );
        assert_eq!(
            interpret(SolverStatus::AlmostSolved).as_str(),
            "almost_solved"
        );
    }

    #[test]
    fn pruning_keeps_the_pareto_front() {
        let rows = [
            row(Some((0, 1.0)), 0.3, 2.0, [0.0; 3]),
            row(Some((0, 1.0)), 0.5, 1.0, [0.0; 3]), // dominated by the first
            row(Some((0, 1.0)), 0.5, 3.0, [0.0; 3]), // kept: larger k
            row(None, 0.2, 1.0, [0.0; 3]),
            row(None, 0.1, 1.0, [0.0; 3]), // smaller ratio wins
        ];
        let p = prune(&rows, &W);
        let labels: Vec<&str> = p.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(labels, vec!["0.1", "0.3", "0.5"]);
        assert_eq!(p[2].push_l1, 3.0);
    }
}
