//! Raw command-line arguments (clap) and their validation into library options.

use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use nalgebra::Point3;

use sensorless::batch::{BatchOptions, Shard};
use sensorless::device::{Device, JawAfterTilt, TiltModel};
use sensorless::mesh::{Units, UnitsChoice};
use sensorless::part::{ChoiceError, LengthChoice, PartChoices, PartOptions};
use sensorless::tolerance::Length;

/// Sensorless orienting of parts: stable poses, push and squeeze functions, tipping, plans.
#[derive(Debug, Parser)]
#[command(name = "sensorless", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Analyse one part: mass, hull, stable poses and their probabilities, push functions, …
    Analyze(AnalyzeArgs),
    /// Write the bundled shapes with known answers into DIR/bundled (bit-for-bit reproducible).
    Generate(GenerateArgs),
    /// The Stable-state Transference Graph G_S(α_T) as text, Graphviz DOT or JSON.
    Graph(GraphArgs),
    /// The shortest sensorless plan of one part (pushes and tilts), verified, with margins.
    Plan(PlanArgs),
    /// Goldberg's shortest push and squeeze plans for one convex polygon (file of `x y` lines).
    Plan2d(Plan2dArgs),
    /// Analyse every mesh under some folders in parallel: one JSONL row per part, a summary.
    Batch(BatchArgs),
    /// Join batch outputs (e.g. of shards) into one file sorted by path, and print the summary.
    Merge(MergeArgs),
    /// Compare feeder designs (jaw, fence limits, tilt limits) over part libraries: a table and a CSV.
    Sweep(SweepArgs),
    /// Drop the part onto the table in random orientations in a rigid-body simulator (rapier):
    /// the dynamic resting-pose distribution against the quasi-static estimators.
    Drop(DropArgs),
    /// Run a plan (the shortest by default) in the rigid-body simulator from random drops, with
    /// actuator and centre-of-mass errors: success rate, failure modes, where it left the model.
    Simulate(SimulateArgs),
    /// The robustness margins of a plan (the shortest by default, or one from a file): each error
    /// kind alone and jointly, the re-centred plan, and the Monte Carlo check.
    Margin(MarginArgs),
    /// A self-contained HTML review report of one part: the analysis with pictures of the poses,
    /// push and squeeze functions, the transference graph, the plan as a storyboard and margins.
    Report(ReportArgs),
    /// Write the part as it rests (a stable face's table frame, or the plan's final pose in its
    /// jaw frame) as a mesh file for a viewer or a simulator.
    Export(ExportArgs),
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(flatten)]
    pub part: PartArgs,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// The face to rest on (a hull face id among `analyze`'s `stable_poses`), in its table frame
    /// [default: the final pose of the shortest plan, in its jaw frame].
    #[arg(long, value_name = "FACE")]
    pub pose: Option<usize>,
    /// The mesh to write: .stl (binary), .obj, .off or .ply (binary).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct MarginArgs {
    #[command(flatten)]
    pub part: PartArgs,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// The plan whose margins to compute instead of the shortest: a `plan --json` document (its
    /// `steps` are read).
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
    /// Toleranced part: unit weight of in-plane vertex displacements in the margin, relative to
    /// the part's diagonal (0: vertices exact).
    #[arg(long, value_name = "REL", default_value_t = 0.0)]
    pub vertex_weight: f64,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub part: PartArgs,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[command(flatten)]
    pub physics: PhysicsArgs,
    /// A plan to run instead of the shortest: a `plan --json` document (its `steps`, `final` and
    /// `goal` are read).
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
    /// Trials.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub trials: usize,
    /// Seed (the same seed gives the same result at any thread count).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Every commanded angle is off by an error uniform within ±DEG.
    #[arg(long, value_name = "DEG", default_value_t = 0.0)]
    pub noise_angle: f64,
    /// The centre of mass is off by an offset uniform in a ball of radius REL × the diagonal.
    #[arg(long, value_name = "REL", default_value_t = 0.0)]
    pub noise_com: f64,
    /// Force a squeezing gripper's jaws press with, in the part's weights.
    #[arg(long, value_name = "WEIGHTS", default_value_t = sensorless::simulation::DEFAULT_GRIP)]
    pub grip_force: f64,
    /// Worker threads (default: all cores); the result does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Emit one JSON document (schema in docs/schema.md) instead of the summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct DropArgs {
    #[command(flatten)]
    pub part: PartArgs,
    #[command(flatten)]
    pub physics: PhysicsArgs,
    /// Coulomb friction between part and table.
    #[arg(long, value_name = "MU", default_value_t = 0.4)]
    pub table_friction: f64,
    /// Drops.
    #[arg(long, value_name = "N", default_value_t = sensorless::simulation::DEFAULT_TRIALS)]
    pub trials: usize,
    /// Seed of the random orientations (the same seed gives the same result at any thread count).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Height of the part's lowest point above the table at release, in part diagonals.
    #[arg(long, value_name = "DIAGONALS", default_value_t = 0.5)]
    pub height: f64,
    /// Initial downward speed, part diagonals per second.
    #[arg(long, value_name = "DIAGONALS_PER_S", default_value_t = 0.0)]
    pub speed: f64,
    /// Initial angular speed about a random axis, degrees per second.
    #[arg(long, value_name = "DEG_PER_S", default_value_t = 0.0)]
    pub spin: f64,
    /// Worker threads (default: all cores); the result does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Emit one JSON document (schema in docs/schema.md) instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// The simulated world's contact and integration settings (`drop`, `simulate`, `analyze
/// --drops`). The part is simulated scaled to a diagonal of 1 m: rigid-body motion under gravity
/// is scale-invariant. The table's friction is the device's (`--table-friction`).
#[derive(Debug, Args)]
pub struct PhysicsArgs {
    /// Coefficient of restitution of the part's contacts.
    #[arg(long, value_name = "E", default_value_t = 0.3)]
    pub restitution: f64,
    /// Integration time step, seconds of the scaled world [default: 1/120 for drops, 1/240 for
    /// plans, whose pushes need the finer step].
    #[arg(long, value_name = "S")]
    pub time_step: Option<f64>,
    /// Substeps of the constraint solver in each time step (rapier's solver iterations; its own
    /// default is 4).
    #[arg(long, value_name = "N", default_value_t = sensorless::simulation::SOLVER_ITERATIONS)]
    pub solver_iterations: usize,
    /// A trial still moving after this many simulated seconds is reported as never at rest.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub max_time: f64,
}

impl PhysicsArgs {
    /// Validated physics settings for running plans (`simulate`, `--simulate`) on a table of
    /// friction `table_friction`.
    pub fn settings(&self, table_friction: f64) -> Result<sensorless::simulation::PhysicsSettings> {
        self.over(
            sensorless::simulation::PhysicsSettings::default(),
            table_friction,
        )
    }

    /// Validated physics settings for drop studies (`drop`, `--drops`).
    pub fn drop_settings(
        &self,
        table_friction: f64,
    ) -> Result<sensorless::simulation::PhysicsSettings> {
        self.over(
            sensorless::simulation::PhysicsSettings::for_drops(),
            table_friction,
        )
    }

    fn over(
        &self,
        base: sensorless::simulation::PhysicsSettings,
        table_friction: f64,
    ) -> Result<sensorless::simulation::PhysicsSettings> {
        let s = sensorless::simulation::PhysicsSettings {
            table_friction,
            restitution: self.restitution,
            time_step: self.time_step.unwrap_or(base.time_step),
            solver_iterations: self.solver_iterations,
            max_time: self.max_time,
            ..base
        };
        s.validate()?;
        Ok(s)
    }
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    #[command(flatten)]
    pub analyze: AnalyzeArgs,
    /// The HTML file to write (self-contained: inline CSS and SVG).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// α_T of the transference graph drawn, in degrees (default: the Theorem's choice, else 0).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub alpha_t: Option<f64>,
}

#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    pub part: PartArgs,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Perturbed copies on which the plan verdict is re-derived (verdict stability; 0: none)
    /// [default: 2].
    #[arg(long, value_name = "N")]
    pub stability_copies: Option<usize>,
    /// Also the shortest plan at each jaw and tilt accuracy of 0.1, 0.25, 0.5, 1, 2 and 5°.
    #[arg(long)]
    pub pareto: bool,
    /// For a part without a plan, also the plan search on each nearby device: one setting
    /// changed (finer accuracy, tilts up to 180°, squeezes, a smoother table, a taller jaw).
    #[arg(long)]
    pub nearby: bool,
    /// Also the dynamic resting-pose distribution from N simulated drops (as `drop` with its
    /// defaults and seed 1; physics from the flags below).
    #[arg(long, value_name = "N")]
    pub drops: Option<usize>,
    /// Also run the verified plan N times in the simulator from random drops, with angle errors
    /// uniform within the device's accuracy (`simulation`; `simulate` has every setting).
    #[arg(long, value_name = "N")]
    pub simulate: Option<usize>,
    /// Also both quasi-static estimators averaged over centres of mass drawn from a Gaussian of
    /// standard deviation SIGMA × the hull diagonal per coordinate (`probabilities.perturbed`;
    /// Goldberg et al. 1999), seed 1.
    #[arg(long, value_name = "SIGMA")]
    pub perturb_com: Option<f64>,
    /// Centres of mass drawn for `--perturb-com`.
    #[arg(long, value_name = "N", default_value_t = 64, requires = "perturb_com")]
    pub perturb_samples: usize,
    #[command(flatten)]
    pub physics: PhysicsArgs,
    /// Emit one JSON document (schema in docs/schema.md) instead of the summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct GraphArgs {
    #[command(flatten)]
    pub part: PartArgs,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// α_T in degrees (default: the Theorem's choice, else 0).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub alpha_t: Option<f64>,
    /// Graphviz DOT output.
    #[arg(long)]
    pub dot: bool,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    #[command(flatten)]
    pub part: PartArgs,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
    /// Actions allowed after the initial push, comma-separated from push, tilt, squeeze.
    #[arg(long, default_value = "push,tilt")]
    pub actions: String,
    /// Largest jaw (or gripper) rotation between two actions, degrees: a fence limited to ±DEG.
    #[arg(long, value_name = "DEG", default_value_t = 180.0)]
    pub max_rotation: f64,
    /// Jaw rotations only in multiples of DEG (an indexed fence).
    #[arg(long, value_name = "DEG")]
    pub rotation_step: Option<f64>,
    /// Tilts only in multiples of DEG (the tilt device's resolution).
    #[arg(long, value_name = "DEG")]
    pub tilt_step: Option<f64>,
    /// Budget: beliefs the search may expand.
    #[arg(long)]
    pub budget: Option<usize>,
    /// Budget: wall time of the search, seconds (default 60, a safety net: the work budget
    /// binds).
    #[arg(long)]
    pub budget_seconds: Option<f64>,
    /// Budget: state transitions the pair bounds and the search may compute (reproducible on
    /// any machine; default 1 000 000, as every command).
    #[arg(long, value_name = "N")]
    pub budget_work: Option<u64>,
    /// Return the re-centred plan (the angles with the best margin).
    #[arg(long)]
    pub robust: bool,
    /// Skip the robustness margins.
    #[arg(long)]
    pub no_margin: bool,
    /// Toleranced part: unit weight of in-plane vertex displacements in the margin, relative to
    /// the part's diagonal (0: vertices exact).
    #[arg(long, value_name = "REL", default_value_t = 0.0)]
    pub vertex_weight: f64,
    /// Also the shortest plan at each jaw and tilt accuracy of 0.1, 0.25, 0.5, 1, 2 and 5°
    /// (length against accuracy; the other device settings as given).
    #[arg(long)]
    pub pareto: bool,
    /// For a part without a plan, also the plan search on each nearby device: one setting
    /// changed (finer accuracy, tilts up to 180°, squeezes, a smoother table, a taller jaw).
    #[arg(long)]
    pub nearby: bool,
}

#[derive(Debug, Args)]
pub struct Plan2dArgs {
    /// Polygon file: one vertex `x y` per line (`#` comments).
    pub polygon: PathBuf,
    /// Centre of mass X,Y (default: the polygon's area centroid).
    #[arg(long, allow_hyphen_values = true)]
    pub center: Option<String>,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Target folder; the shapes go into DIR/bundled.
    pub dir: PathBuf,
    /// JSON output: the files written.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct BatchArgs {
    /// Folders searched recursively for .stl/.obj/.off/.ply (any case); files are taken as given.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Results, one JSON row per part in path order.
    #[arg(short, long, value_name = "FILE", default_value = "results.jsonl")]
    pub output: PathBuf,
    /// Also write one CSV line per part.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Worker threads (default: available cores).
    #[arg(short, long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Keep every N-th part starting at K (0-based: K = 0 … N-1) of the sorted list.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Continue an interrupted run: keep the rows in the output, analyse only the missing parts.
    #[arg(long, conflicts_with = "overwrite")]
    pub resume: bool,
    /// Replace an existing output (by default a non-empty output is refused).
    #[arg(long)]
    pub overwrite: bool,
    /// Wall-clock limit per part, seconds: the part stops at its next checkpoint and is a
    /// `timeout` row naming the stage it was in.
    #[arg(long, value_name = "S")]
    pub timeout_per_part: Option<f64>,
    /// Plan search budget per part, seconds (default 60, a safety net: the work budget binds).
    #[arg(long, value_name = "S")]
    pub plan_budget_seconds: Option<f64>,
    /// Plan search budget per part, beliefs expanded (default 100 000, as `analyze`).
    #[arg(long, value_name = "N")]
    pub plan_budget_beliefs: Option<usize>,
    /// Plan search budget per part, state transitions (reproducible on any machine; default
    /// 1 000 000, as every command).
    #[arg(long, value_name = "N")]
    pub plan_budget_work: Option<u64>,
    /// Perturbed copies on which each part's plan verdict is re-derived (verdict stability; 0:
    /// none) [default: 2].
    #[arg(long, value_name = "N")]
    pub stability_copies: Option<usize>,
    /// Also each part's shortest plan at each jaw and tilt accuracy of 0.1, 0.25, 0.5, 1, 2 and
    /// 5° (`pareto` in every row; the summary counts the parts with a plan at each).
    #[arg(long)]
    pub pareto: bool,
    /// For each part without a plan, also the plan search on each nearby device (`nearby` in
    /// every row; the summary counts the parts each change orients).
    #[arg(long)]
    pub nearby: bool,
    /// Also run each part's verified plan N times in the rigid-body simulator from random drops,
    /// with angle errors uniform within the device's accuracy (`simulation` in every row; the
    /// summary counts the plans succeeding in at least 99 % of their trials).
    #[arg(long, value_name = "N")]
    pub simulate: Option<usize>,
    /// With --resume: analyse again the parts whose earlier rows were computed with other
    /// options or another version, instead of refusing to resume.
    #[arg(long, requires = "resume")]
    pub recompute: bool,
    /// Also write a self-contained HTML library report to FILE (counts, histograms, a sortable
    /// table of the parts) and each analysed part's report into FILE's folder `<stem>_parts/`.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub part: PartOptionArgs,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// `sweep`: designs from a file, or the Cartesian product of the list flags.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Folders searched recursively for meshes; files are taken as given.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Design file (JSON, see `sensorless::sweep`); replaces the design flags below.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["jaw", "max_rotation", "rotation_step", "max_tilt", "tilt_step", "tilt"])]
    pub design: Option<PathBuf>,
    /// Jaws to compare: pusher, gripper.
    #[arg(long, value_name = "LIST", default_value = "pusher")]
    pub jaw: String,
    /// Largest rotations between actions, degrees (180: any).
    #[arg(long, value_name = "LIST", default_value = "180")]
    pub max_rotation: String,
    /// Rotation steps, degrees (`free`: continuous).
    #[arg(long, value_name = "LIST", default_value = "free")]
    pub rotation_step: String,
    /// Tilt limits, degrees.
    #[arg(long, value_name = "LIST", default_value = "90")]
    pub max_tilt: String,
    /// Tilt resolutions, degrees (`free`: continuous).
    #[arg(long, value_name = "LIST", default_value = "free")]
    pub tilt_step: String,
    /// Whether the device tilts: on, off.
    #[arg(long, value_name = "LIST", default_value = "on")]
    pub tilt: String,
    /// One CSV line per part and design.
    /// Also write a self-contained HTML report of the sweep to FILE (the design table, a chart
    /// of the share each design orients, a sortable table of every part under every design).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    #[arg(long, value_name = "FILE", default_value = "sweep.csv")]
    pub csv: PathBuf,
    /// Print the whole report as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: available cores).
    #[arg(short, long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Wall-clock limit per part (all designs), seconds.
    #[arg(long, value_name = "S")]
    pub timeout_per_part: Option<f64>,
    /// Beliefs each plan search may expand (default 100 000, as every command).
    #[arg(long, value_name = "N")]
    pub budget: Option<usize>,
    /// Wall time of each plan search, seconds (default 60, a safety net: the work budget binds).
    #[arg(long, value_name = "S")]
    pub budget_seconds: Option<f64>,
    /// State transitions each plan search may compute (default 1 000 000, as every command).
    #[arg(long, value_name = "N")]
    pub budget_work: Option<u64>,
    /// Skip the robustness margins.
    #[arg(long)]
    pub no_margin: bool,
    #[command(flatten)]
    pub part: PartOptionArgs,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The merged results file (written after every input is read, so it may be one of them).
    #[arg(value_name = "OUT")]
    pub output: PathBuf,
    /// Results files to join.
    #[arg(required = true, value_name = "IN")]
    pub inputs: Vec<PathBuf>,
    /// Also write one CSV line per part.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

impl BatchArgs {
    /// Validates the raw arguments into batch options (resumed rows are added by the caller).
    pub fn options(&self) -> Result<BatchOptions> {
        if self.part.com.is_some() {
            bail!("--com gives one part's centre of mass; it cannot apply to a whole batch");
        }
        let mut options = BatchOptions::new().part(self.part.options()?);
        if let Some(n) = jobs(self.jobs)? {
            options = options.jobs(n);
        }
        if let Some(spec) = &self.shard {
            options = options.shard(spec.parse::<Shard>()?);
        }
        if let Some(limit) = timeout_per_part(self.timeout_per_part)? {
            options = options.timeout_per_part(limit);
        }
        let mut analyze = BatchOptions::new().analyze;
        analyze.plan.device = self.device.device()?;
        if let Some(s) = self.plan_budget_seconds {
            analyze.plan.budget_seconds = s;
        }
        if let Some(n) = self.plan_budget_beliefs {
            analyze.plan.budget_beliefs = n;
        }
        if let Some(n) = self.plan_budget_work {
            analyze.plan.budget_work = Some(n);
        }
        if let Some(n) = self.stability_copies {
            analyze.stability_copies = n;
        }
        analyze.pareto = self.pareto;
        analyze.nearby = self.nearby;
        if let Some(trials) = self.simulate {
            analyze.simulate = Some((
                sensorless::simulation::PhysicsSettings {
                    table_friction: analyze.plan.device.table_friction,
                    ..sensorless::simulation::PhysicsSettings::default()
                },
                simulate_settings(trials, &analyze.plan.device)?,
            ));
        }
        if let Err(e) = analyze.plan.validate() {
            bail!("--plan-budget-seconds/--plan-budget-beliefs/--plan-budget-work: {e}");
        }
        Ok(options.analyze(analyze))
    }
}

impl AnalyzeArgs {
    /// The part options and the analysis options these arguments ask for.
    pub fn options(&self) -> Result<(PartOptions, sensorless::analysis::AnalyzeOptions)> {
        let options = self.part.options()?;
        let mut analyze = sensorless::analysis::AnalyzeOptions::default();
        analyze.plan.device = self.device.device()?;
        if let Some(m) = analyze.margin.as_mut() {
            m.device = analyze.plan.device;
        }
        if let Some(n) = self.stability_copies {
            analyze.stability_copies = n;
        }
        analyze.pareto = self.pareto;
        analyze.nearby = self.nearby;
        if let Some(sigma) = self.perturb_com {
            if let Err(e) = sensorless::pose::check_perturbation(sigma, self.perturb_samples) {
                bail!("--perturb-com/--perturb-samples: {e}");
            }
            analyze.perturb = Some((sigma, self.perturb_samples, 1));
        }
        if let Some(trials) = self.drops {
            let drop = sensorless::simulation::DropSettings {
                trials,
                ..Default::default()
            };
            drop.validate()?;
            analyze.drops = Some((
                self.physics
                    .drop_settings(analyze.plan.device.table_friction)?,
                drop,
            ));
        }
        if let Some(trials) = self.simulate {
            let settings = simulate_settings(trials, &analyze.plan.device)?;
            analyze.simulate = Some((
                self.physics.settings(analyze.plan.device.table_friction)?,
                settings,
            ));
        }
        Ok((options, analyze))
    }
}

/// The execution settings of `--simulate N` (`analyze`, `batch`): the default jaw, angle errors
/// uniform within the device's accuracy (the smaller of jaw and tilt), seed 1.
pub fn simulate_settings(
    trials: usize,
    device: &Device,
) -> Result<sensorless::simulation::ExecuteSettings> {
    if trials == 0 {
        bail!("--simulate needs at least one trial");
    }
    Ok(sensorless::simulation::ExecuteSettings::for_device(
        trials, device,
    ))
}

/// `--jobs N`, checked (at least 1).
pub fn jobs(n: Option<usize>) -> Result<Option<NonZeroUsize>> {
    match n {
        None => Ok(None),
        Some(n) => match NonZeroUsize::new(n) {
            Some(n) => Ok(Some(n)),
            None => bail!("--jobs must be at least 1"),
        },
    }
}

/// `--timeout-per-part S`, checked (a positive, representable number of seconds).
pub fn timeout_per_part(s: Option<f64>) -> Result<Option<Duration>> {
    match s {
        None => Ok(None),
        Some(s) => match Duration::try_from_secs_f64(s) {
            Ok(limit) if !limit.is_zero() => Ok(Some(limit)),
            _ => bail!("--timeout-per-part takes a positive number of seconds, got {s}"),
        },
    }
}

/// The device (every command that plans or tilts).
#[derive(Debug, Args)]
pub struct DeviceArgs {
    /// Largest tilt of the device, degrees, in (0, 180].
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 90.0,
        allow_hyphen_values = true
    )]
    pub max_tilt: f64,
    /// How a tilt moves the part: `rolling` (the device turns the part by the whole tilt, rolling
    /// it over facets that meet the table) or `pivot` (the paper's Eq. 2: about the jaw edge up to
    /// where the face across it meets the table).
    #[arg(long, value_enum, default_value = "rolling")]
    pub tilt_model: TiltModelArg,
    /// Where the one jaw is after a tilt: `stays` (same direction) or `far-side` (turned by 180°).
    #[arg(long, value_enum, default_value = "stays")]
    pub jaw_after_tilt: JawAfterTiltArg,
    /// Accuracy of every jaw turn, degrees: plans keep every turn at least this far from every
    /// critical value.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.5,
        allow_hyphen_values = true
    )]
    pub jaw_accuracy: f64,
    /// Accuracy of every tilt, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.5,
        allow_hyphen_values = true
    )]
    pub tilt_accuracy: f64,
    /// Sets both accuracies, degrees (overrides --jaw-accuracy and --tilt-accuracy).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub accuracy: Option<f64>,
    /// Friction coefficient between jaw and part: pushes within atan(MU) of a breakpoint, and
    /// pushes that turn the part over an edge whose perpendicular from the centre of mass misses
    /// it by less than atan(MU) (the jaw may stop there), are taken as undetermined.
    #[arg(
        long,
        value_name = "MU",
        default_value_t = 0.03,
        allow_hyphen_values = true
    )]
    pub jaw_friction: f64,
    /// Height of the jaw's face above the table, relative to the part's diagonal, in [0, 1]: the
    /// jaw touches the part up to this height (0: the paper's jaw, on the resting face only).
    #[arg(
        long,
        value_name = "DIAGONALS",
        default_value_t = 0.02,
        allow_hyphen_values = true
    )]
    pub jaw_height: f64,
    /// Width of the jaw's face, relative to the part's diagonal, in (0, 100]: plans report where a
    /// jaw met centred on the part's centre of mass is narrower than the part's footprint is
    /// across (the model assumes it reaches every point it can touch), and the simulator's jaw is
    /// this wide.
    #[arg(
        long,
        value_name = "DIAGONALS",
        default_value_t = 4.0,
        allow_hyphen_values = true
    )]
    pub jaw_width: f64,
    /// Friction coefficient between part and table, in [0, 2]: a push whose lift friction is at
    /// most MU lifts the part over its far edge, and plans do not use it.
    #[arg(
        long,
        value_name = "MU",
        default_value_t = 0.4,
        allow_hyphen_values = true
    )]
    pub table_friction: f64,
    /// How far a part released from a tilt may land turned about the vertical, degrees, in
    /// [0, 10]: after n tilts since the last push, plans keep the next push n times this further
    /// from every push breakpoint (0: landings as the quasi-static model puts them).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 3.5,
        allow_hyphen_values = true
    )]
    pub release_yaw: f64,
    /// Speed the jaw is driven at, in diagonals per second of the part scaled to a diagonal of
    /// 1 m, in (0, 10]: a part of diagonal D metres pushed at V m/s is the scaled part at
    /// V / √(D / 1 m) (a 100 mm part at 25 mm/s: 0.079). The simulator drives its jaw at this
    /// speed, and plans report the pushes whose impact may tip the part at it.
    #[arg(
        long,
        value_name = "DIAGONALS_PER_S",
        default_value_t = 0.25,
        allow_hyphen_values = true
    )]
    pub jaw_speed: f64,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum TiltModelArg {
    Rolling,
    Pivot,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum JawAfterTiltArg {
    Stays,
    FarSide,
}

impl DeviceArgs {
    /// The device, checked; errors name the flag and say the range in degrees.
    pub fn device(&self) -> Result<Device> {
        let (jaw, tilt) = match self.accuracy {
            Some(a) => (a, a),
            None => (self.jaw_accuracy, self.tilt_accuracy),
        };
        let d = Device {
            max_tilt: self.max_tilt.to_radians(),
            tilt_model: match self.tilt_model {
                TiltModelArg::Rolling => TiltModel::Rolling,
                TiltModelArg::Pivot => TiltModel::Pivot,
            },
            jaw_after_tilt: match self.jaw_after_tilt {
                JawAfterTiltArg::Stays => JawAfterTilt::Stays,
                JawAfterTiltArg::FarSide => JawAfterTilt::FarSide,
            },
            jaw_accuracy: jaw.to_radians(),
            tilt_accuracy: tilt.to_radians(),
            jaw_friction: self.jaw_friction,
            jaw_height: self.jaw_height,
            jaw_width: self.jaw_width,
            table_friction: self.table_friction,
            release_yaw: self.release_yaw.to_radians(),
            jaw_speed: self.jaw_speed,
            ..Device::default()
        };
        if let Err((field, detail)) = d.validate() {
            let flag = match field {
                "max_tilt" => "--max-tilt",
                "jaw_accuracy" => "--jaw-accuracy (or --accuracy)",
                "tilt_accuracy" => "--tilt-accuracy (or --accuracy)",
                "jaw_friction" => "--jaw-friction",
                "jaw_height" => "--jaw-height",
                "jaw_width" => "--jaw-width",
                "table_friction" => "--table-friction",
                "release_yaw" => "--release-yaw",
                "jaw_speed" => "--jaw-speed",
                other => other,
            };
            bail!("{flag}: {detail}");
        }
        Ok(d)
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum UnitsArg {
    M,
    Mm,
    In,
    Auto,
}

/// One part and its options.
#[derive(Debug, Args)]
pub struct PartArgs {
    /// Mesh file: STL, OBJ, OFF or PLY.
    pub path: PathBuf,
    #[command(flatten)]
    pub options: PartOptionArgs,
}

impl PartArgs {
    /// Validates the raw arguments into library options.
    pub fn options(&self) -> Result<PartOptions> {
        self.options.options()
    }
}

/// Options shared by every command that reads parts.
#[derive(Debug, Args)]
pub struct PartOptionArgs {
    /// Units of the file's coordinates (default: as in the file, reported as such).
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Centre of mass X,Y,Z in file coordinates, overriding the uniform-density centroid.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub com: Option<String>,
    /// Coplanarity distance for merging hull triangles, relative to the part's diagonal.
    #[arg(long, value_name = "REL")]
    pub coplanar_distance: Option<f64>,
    /// Coplanarity angle for merging hull triangles, degrees (numerical; default 1e-4 rad).
    #[arg(long, value_name = "DEG")]
    pub coplanar_angle: Option<f64>,
    /// Band around an edge in which the projected centre of mass is a floating-point tie,
    /// relative to the diagonal (numerical; the physical band comes from --part-tolerance).
    #[arg(long, value_name = "REL")]
    pub marginal: Option<f64>,
    /// Geometric tolerance of the part: its real surface lies within REL × its diagonal of the
    /// mesh (default 1e-3). Faces one face within it are merged; poses it could lose are not stable.
    #[arg(long, value_name = "REL", conflicts_with = "part_tolerance_length")]
    pub part_tolerance: Option<f64>,
    /// The part tolerance as a length in the part's units (needs --units).
    #[arg(long, value_name = "L")]
    pub part_tolerance_length: Option<f64>,
    /// Uncertainty of the centre of mass: it lies within REL × the diagonal of the computed one
    /// (default 1e-3).
    #[arg(long, value_name = "REL", conflicts_with = "com_uncertainty_length")]
    pub com_uncertainty: Option<f64>,
    /// The centre-of-mass uncertainty as a length in the part's units (needs --units).
    #[arg(long, value_name = "L")]
    pub com_uncertainty_length: Option<f64>,
    /// Memory one part may use, MiB (default 4096): a mesh of more triangles than that holds
    /// (about 300 bytes each) is refused as too_large before it is read into memory.
    #[arg(long, value_name = "MIB")]
    pub memory_budget: Option<u64>,
}

impl PartOptionArgs {
    /// Validates the raw arguments into library options ([`PartChoices::options`], the rule the
    /// Python package applies too), naming the flag a refusal is about.
    pub fn options(&self) -> Result<PartOptions> {
        let units = match self.units {
            None => UnitsChoice::AsInFile,
            Some(UnitsArg::M) => UnitsChoice::Declared(Units::M),
            Some(UnitsArg::Mm) => UnitsChoice::Declared(Units::Mm),
            Some(UnitsArg::In) => UnitsChoice::Declared(Units::In),
            Some(UnitsArg::Auto) => UnitsChoice::Auto,
        };
        let length = |rel: Option<f64>, abs: Option<f64>| match (rel, abs) {
            (_, Some(a)) => Some(Length::Absolute(a)),
            (Some(r), None) => Some(Length::Relative(r)),
            (None, None) => None,
        };
        let choices = PartChoices {
            units,
            com: self.com.as_deref().map(parse_point).transpose()?,
            coplanar_distance: self.coplanar_distance,
            coplanar_angle_deg: self.coplanar_angle,
            marginal: self.marginal,
            part_tolerance: length(self.part_tolerance, self.part_tolerance_length),
            com_uncertainty: length(self.com_uncertainty, self.com_uncertainty_length),
            memory_budget_mib: self.memory_budget,
        };
        choices.options().map_err(|e| match e {
            ChoiceError::LengthWithoutUnits(which) => {
                let flag = match which {
                    LengthChoice::PartTolerance => "--part-tolerance-length",
                    LengthChoice::ComUncertainty => "--com-uncertainty-length",
                };
                anyhow::anyhow!(
                    "{flag} is a length in the part's units: give --units m|mm|in|auto too"
                )
            }
            ChoiceError::NoMemory => anyhow::anyhow!("--memory-budget must be at least 1 MiB"),
            ChoiceError::Tolerance(why) => anyhow::anyhow!(why),
        })
    }
}

fn parse_point(s: &str) -> Result<Point3<f64>> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("--com takes X,Y,Z (three comma-separated numbers), got {s:?}");
    }
    let mut c = [0.0; 3];
    for (slot, p) in c.iter_mut().zip(&parts) {
        *slot = p
            .parse::<f64>()
            .map_err(|_| anyhow::anyhow!("--com: {p:?} is not a number"))?;
        if !slot.is_finite() {
            bail!("--com: {p:?} is not finite");
        }
    }
    Ok(Point3::new(c[0], c[1], c[2]))
}
