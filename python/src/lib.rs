//! `sensorless._native`: the library's commands for Python, as the CLI's JSON documents.
//!
//! Every function takes the part (a path, or the bytes of a vertex and a triangle array) and the
//! options as one JSON object (the Python package turns keyword arguments into it, so unknown or
//! mistyped options are errors naming the option), runs the library with the GIL released, and
//! returns the command's `--json` document as text: the Python package parses it into dicts and
//! numpy arrays. Documents are built by the same library functions the CLI calls, so a document
//! from Python equals the CLI's for the same part and options.
//!
//! Errors are `NativeError(kind, message)`: `kind` is the error kind of the CLI's error documents
//! (`open_mesh`, `truncated`, …) for a rejected part, `options` for bad options, `batch` for a
//! batch that cannot run.

use std::path::PathBuf;

use nalgebra::Point3;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use serde::Deserialize;

use sensorless::analysis::{
    analyze_with, drop_report, export_pose, graph_report, margin_report, plan_report,
    review_document, simulation_report, AnalyzeOptions, PlanReportOptions, PlanToRun, PoseChoice,
};
use sensorless::batch::{pending, run_batch, BatchOptions, BatchSummary, JsonlWriter, OpenMode};
use sensorless::device::{Device, JawAfterTilt, TiltModel};
use sensorless::hull::FaceId;
use sensorless::margin::MarginOptions;
use sensorless::mesh::{guess_units, mesh_from_triangles, Units, UnitsChoice};
use sensorless::part::{ChoiceError, Part, PartChoices, PartOptions};
use sensorless::plan::PlanOptions;
use sensorless::report::part_report;
use sensorless::simulation::{DropSettings, ExecuteSettings, JawSettings, PhysicsSettings};
use sensorless::tolerance::Length;

/// The allocator the CLI uses (its doc says why); the extension is a program using the library.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

create_exception!(
    _native,
    NativeError,
    PyException,
    "An error of the sensorless library: args are (kind, message)."
);

fn error(kind: &str, message: impl std::fmt::Display) -> PyErr {
    NativeError::new_err((kind.to_string(), message.to_string()))
}

/// The options of every function, as the CLI's flags (angles in degrees, like the flags). Fields
/// a function does not use are rejected by the Python package before they get here.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Options {
    // The part.
    units: Option<String>,
    com: Option<[f64; 3]>,
    part_tolerance: Option<f64>,
    com_uncertainty: Option<f64>,
    coplanar_distance: Option<f64>,
    coplanar_angle: Option<f64>,
    marginal: Option<f64>,
    memory_budget: Option<u64>,
    // The device.
    max_tilt: Option<f64>,
    tilt_model: Option<TiltModel>,
    jaw_after_tilt: Option<JawAfterTilt>,
    jaw_accuracy: Option<f64>,
    tilt_accuracy: Option<f64>,
    accuracy: Option<f64>,
    jaw_friction: Option<f64>,
    jaw_height: Option<f64>,
    jaw_width: Option<f64>,
    table_friction: Option<f64>,
    release_yaw: Option<f64>,
    jaw_speed: Option<f64>,
    // The analysis.
    stability_copies: Option<usize>,
    pareto: Option<bool>,
    nearby: Option<bool>,
    drops: Option<usize>,
    simulate: Option<usize>,
    margin: Option<bool>,
    robust: Option<bool>,
    /// `graph`: α_T in degrees, as the CLI's `--alpha-t`.
    alpha_t: Option<f64>,
    /// `margin`: the weight of vertex displacements, relative to the diagonal.
    vertex_weight: Option<f64>,
    // The simulator (`drop`, `simulate`), as the CLI's flags of those commands.
    trials: Option<usize>,
    seed: Option<u64>,
    restitution: Option<f64>,
    time_step: Option<f64>,
    solver_iterations: Option<usize>,
    max_time: Option<f64>,
    height: Option<f64>,
    speed: Option<f64>,
    spin: Option<f64>,
    noise_angle: Option<f64>,
    noise_com: Option<f64>,
    grip_force: Option<f64>,
    // The batch.
    jobs: Option<usize>,
    timeout_per_part: Option<f64>,
    recompute: Option<bool>,
}

impl Options {
    fn parse(json: &str) -> PyResult<Options> {
        serde_json::from_str(json).map_err(|e| error("options", e))
    }

    fn part(&self) -> PyResult<PartOptions> {
        let units = match self.units.as_deref() {
            None => UnitsChoice::AsInFile,
            Some("m") => UnitsChoice::Declared(Units::M),
            Some("mm") => UnitsChoice::Declared(Units::Mm),
            Some("in") => UnitsChoice::Declared(Units::In),
            Some("auto") => UnitsChoice::Auto,
            Some(other) => {
                return Err(error(
                    "options",
                    format!("units: {other:?} is not one of m, mm, in, auto"),
                ))
            }
        };
        // The command line's rule (PartChoices::options); the keywords name the relative forms.
        let choices = PartChoices {
            units,
            com: self.com.map(|[x, y, z]| Point3::new(x, y, z)),
            coplanar_distance: self.coplanar_distance,
            coplanar_angle_deg: self.coplanar_angle,
            marginal: self.marginal,
            part_tolerance: self.part_tolerance.map(Length::Relative),
            com_uncertainty: self.com_uncertainty.map(Length::Relative),
            memory_budget_mib: self.memory_budget,
        };
        choices.options().map_err(|e| match e {
            ChoiceError::NoMemory => error("options", "memory_budget must be at least 1 MiB"),
            e => error("options", e),
        })
    }

    fn device(&self) -> PyResult<Device> {
        let base = Device::default();
        let (jaw, tilt) = match self.accuracy {
            Some(a) => (Some(a), Some(a)),
            None => (self.jaw_accuracy, self.tilt_accuracy),
        };
        let device = Device {
            max_tilt: self.max_tilt.map_or(base.max_tilt, f64::to_radians),
            tilt_model: self.tilt_model.unwrap_or(base.tilt_model),
            jaw_after_tilt: self.jaw_after_tilt.unwrap_or(base.jaw_after_tilt),
            jaw_accuracy: jaw.map_or(base.jaw_accuracy, f64::to_radians),
            tilt_accuracy: tilt.map_or(base.tilt_accuracy, f64::to_radians),
            jaw_friction: self.jaw_friction.unwrap_or(base.jaw_friction),
            jaw_height: self.jaw_height.unwrap_or(base.jaw_height),
            jaw_width: self.jaw_width.unwrap_or(base.jaw_width),
            table_friction: self.table_friction.unwrap_or(base.table_friction),
            release_yaw: self.release_yaw.map_or(base.release_yaw, f64::to_radians),
            jaw_speed: self.jaw_speed.unwrap_or(base.jaw_speed),
            ..base
        };
        device
            .validate()
            .map_err(|(field, detail)| error("options", format!("{field}: {detail}")))?;
        Ok(device)
    }

    /// The plan search's options: the default budget, on the device.
    fn plan(&self) -> PyResult<PlanOptions> {
        let plan = PlanOptions::default().device(self.device()?);
        plan.validate().map_err(|e| error("options", e))?;
        Ok(plan)
    }

    /// The physics over `base` (plans' or drops' defaults) on a table of friction
    /// `table_friction`, as the CLI's physics flags.
    fn physics(&self, base: PhysicsSettings, table_friction: f64) -> PyResult<PhysicsSettings> {
        let s = PhysicsSettings {
            table_friction,
            restitution: self.restitution.unwrap_or(base.restitution),
            time_step: self.time_step.unwrap_or(base.time_step),
            solver_iterations: self.solver_iterations.unwrap_or(base.solver_iterations),
            max_time: self.max_time.unwrap_or(base.max_time),
            ..base
        };
        s.validate().map_err(|e| error("options", e))?;
        Ok(s)
    }

    /// The analysis options over `base` (the CLI's `analyze` starts from the library default,
    /// its `batch` from the batch default).
    fn analyze(&self, mut base: AnalyzeOptions) -> PyResult<AnalyzeOptions> {
        base.plan.device = self.device()?;
        if let Some(m) = base.margin.as_mut() {
            m.device = base.plan.device;
        }
        if let Some(n) = self.stability_copies {
            base.stability_copies = n;
        }
        base.pareto = self.pareto.unwrap_or(false);
        base.nearby = self.nearby.unwrap_or(false);
        let physics = PhysicsSettings {
            table_friction: base.plan.device.table_friction,
            ..PhysicsSettings::default()
        };
        if let Some(trials) = self.drops {
            let drop = DropSettings {
                trials,
                ..DropSettings::default()
            };
            drop.validate().map_err(|e| error("options", e))?;
            base.drops = Some((
                PhysicsSettings {
                    table_friction: physics.table_friction,
                    ..PhysicsSettings::for_drops()
                },
                drop,
            ));
        }
        if let Some(trials) = self.simulate {
            if trials == 0 {
                return Err(error("options", "simulate needs at least one trial"));
            }
            base.simulate = Some((
                physics,
                ExecuteSettings::for_device(trials, &base.plan.device),
            ));
        }
        base.plan.validate().map_err(|e| error("options", e))?;
        Ok(base)
    }
}

/// A part given from Python: a file, or a triangle mesh as little-endian f64 vertex coordinates
/// (x, y, z per vertex) and u32 triangle indices, with a name for messages and documents.
#[derive(FromPyObject)]
enum Source {
    #[pyo3(transparent)]
    Path(PathBuf),
    Mesh(Vec<u8>, Vec<u8>, String),
}

fn load(source: &Source, options: &PartOptions) -> PyResult<Part> {
    let rejected = |e: sensorless::part::PartError| error(e.kind(), e);
    match source {
        Source::Path(path) => Part::load(path, options).map_err(rejected),
        Source::Mesh(vertices, triangles, name) => {
            if vertices.len() % 24 != 0 || triangles.len() % 12 != 0 {
                return Err(error(
                    "options",
                    "vertices must be n × 3 float64 and faces m × 3 integer indices",
                ));
            }
            let f = |c: &[u8]| f64::from_le_bytes(c.try_into().expect("8 bytes"));
            let points: Vec<Point3<f64>> = vertices
                .chunks_exact(24)
                .map(|v| Point3::new(f(&v[0..8]), f(&v[8..16]), f(&v[16..24])))
                .collect();
            let u = |c: &[u8]| u32::from_le_bytes(c.try_into().expect("4 bytes"));
            let tris: Vec<[u32; 3]> = triangles
                .chunks_exact(12)
                .map(|t| [u(&t[0..4]), u(&t[4..8]), u(&t[8..12])])
                .collect();
            let units = match options.units {
                UnitsChoice::AsInFile => Units::AsInFile,
                UnitsChoice::Declared(u) => u,
                UnitsChoice::Auto => {
                    let (lo, hi) = points.iter().fold(
                        (
                            Point3::from([f64::INFINITY; 3]),
                            Point3::from([f64::NEG_INFINITY; 3]),
                        ),
                        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
                    );
                    guess_units((hi - lo).norm()).unwrap_or(Units::AsInFile)
                }
            };
            let mesh = mesh_from_triangles(
                PathBuf::from(name),
                points,
                tris,
                units,
                &options.tolerances,
            )
            .map_err(|e| error(e.kind(), e))?;
            Part::from_mesh(mesh, options).map_err(rejected)
        }
    }
}

fn to_json<T: serde::Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| error("internal", e))
}

/// The `analyze --json` document of a part.
#[pyfunction]
fn analyze(py: Python<'_>, source: Source, options: &str) -> PyResult<String> {
    let options = Options::parse(options)?;
    let part_options = options.part()?;
    let analyze = options.analyze(AnalyzeOptions::default())?;
    py.detach(|| {
        let part = load(&source, &part_options)?;
        to_json(&analyze_with(&part, &analyze))
    })
}

/// The `plan --json` document of a part.
#[pyfunction]
fn plan(py: Python<'_>, source: Source, options: &str) -> PyResult<String> {
    let options = Options::parse(options)?;
    let part_options = options.part()?;
    let plan_options = options.plan()?;
    let report = PlanReportOptions {
        margin: options.margin.unwrap_or(true).then(MarginOptions::default),
        pareto: options.pareto.unwrap_or(false),
        nearby: options.nearby.unwrap_or(false),
        recentre: options.robust.unwrap_or(false),
    };
    py.detach(|| {
        let part = load(&source, &part_options)?;
        let doc = plan_report(&part, &plan_options, &report).map_err(|e| error("plan", e))?;
        to_json(&doc)
    })
}

/// The `graph --json` document of a part: G_S(α_T).
#[pyfunction]
fn graph(py: Python<'_>, source: Source, options: &str) -> PyResult<String> {
    let options = Options::parse(options)?;
    let part_options = options.part()?;
    let device = options.device()?;
    py.detach(|| {
        let part = load(&source, &part_options)?;
        let alpha_t = options.alpha_t.map(f64::to_radians);
        let doc = graph_report(&part, &device, alpha_t).map_err(|e| error("graph", e))?;
        to_json(&doc)
    })
}

/// The `drop --json` document of a part: the dynamic resting-pose distribution.
#[pyfunction]
#[pyo3(name = "drop")]
fn drops(py: Python<'_>, source: Source, options: &str) -> PyResult<String> {
    let options = Options::parse(options)?;
    let part_options = options.part()?;
    let physics = options.physics(
        PhysicsSettings::for_drops(),
        options.table_friction.unwrap_or(0.4),
    )?;
    let base = DropSettings::default();
    let settings = DropSettings {
        trials: options.trials.unwrap_or(base.trials),
        seed: options.seed.unwrap_or(base.seed),
        height: options.height.unwrap_or(base.height),
        speed: options.speed.unwrap_or(base.speed),
        spin: options.spin.map_or(base.spin, f64::to_radians),
    };
    settings.validate().map_err(|e| error("options", e))?;
    py.detach(|| {
        let part = load(&source, &part_options)?;
        let doc = drop_report(&part, &physics, &settings).map_err(|e| error("simulation", e))?;
        to_json(&doc)
    })
}

/// A plan given from Python: the JSON text of a `plan` document and what to call it in
/// documents (its file, or `given`).
fn given_plan(plan: Option<(String, String)>) -> PyResult<Option<(PlanToRun, String)>> {
    plan.map(|(text, name)| {
        PlanToRun::from_json(&text)
            .map(|p| (p, name))
            .map_err(|e| error("options", format!("plan: {e}")))
    })
    .transpose()
}

/// The `simulate --json` document of a part: `plan` ([`given_plan`]; the shortest when None)
/// run in the simulator.
#[pyfunction]
#[pyo3(signature = (source, plan, options))]
fn simulate(
    py: Python<'_>,
    source: Source,
    plan: Option<(String, String)>,
    options: &str,
) -> PyResult<String> {
    let options = Options::parse(options)?;
    let part_options = options.part()?;
    let device = options.device()?;
    let physics = options.physics(PhysicsSettings::default(), device.table_friction)?;
    let plan = given_plan(plan)?;
    let mut jaw = JawSettings::for_device(&device);
    jaw.grip = options.grip_force.unwrap_or(jaw.grip);
    let settings = ExecuteSettings {
        trials: options.trials.unwrap_or(100),
        seed: options.seed.unwrap_or(1),
        noise_angle: options.noise_angle.unwrap_or(0.0).to_radians(),
        noise_com: options.noise_com.unwrap_or(0.0),
        jaw,
        drop: DropSettings::default(),
    };
    py.detach(|| {
        let part = load(&source, &part_options)?;
        let doc = simulation_report(&part, &device, plan, &physics, &settings)
            .map_err(|e| error("simulation", e))?;
        to_json(&doc)
    })
}

/// The `margin --json` document of a part: the margins of `plan` ([`given_plan`]; the shortest
/// when None).
#[pyfunction]
#[pyo3(signature = (source, plan, options))]
fn margin(
    py: Python<'_>,
    source: Source,
    plan: Option<(String, String)>,
    options: &str,
) -> PyResult<String> {
    let options = Options::parse(options)?;
    let part_options = options.part()?;
    let plan_options = options.plan()?;
    let steps = given_plan(plan)?.map(|(p, name)| (p.steps, name));
    let weights = MarginOptions::default().vertex_weight(options.vertex_weight.unwrap_or(0.0));
    py.detach(|| {
        let part = load(&source, &part_options)?;
        let doc =
            margin_report(&part, &plan_options, steps, &weights).map_err(|e| error("margin", e))?;
        to_json(&doc)
    })
}

/// The `export --json` document: the part written to `output` as it rests on face `pose` (its
/// table frame), or in the final pose of the shortest plan (its jaw frame) when None.
#[pyfunction]
#[pyo3(signature = (source, output, pose, options))]
fn export(
    py: Python<'_>,
    source: Source,
    output: PathBuf,
    pose: Option<usize>,
    options: &str,
) -> PyResult<String> {
    let options = Options::parse(options)?;
    let part_options = options.part()?;
    let plan_options = options.plan()?;
    let choice = pose.map_or(PoseChoice::PlanFinal, |f| PoseChoice::Face(FaceId(f)));
    py.detach(|| {
        let part = load(&source, &part_options)?;
        let doc =
            export_pose(&part, choice, &plan_options, &output).map_err(|e| error("export", e))?;
        to_json(&doc)
    })
}

/// The `report --json` document of a part (the review document), with its HTML report written
/// to `output`; `alpha_t` (degrees) chooses the transference graph drawn.
#[pyfunction]
#[pyo3(signature = (source, output, alpha_t, options))]
fn report(
    py: Python<'_>,
    source: Source,
    output: PathBuf,
    alpha_t: Option<f64>,
    options: &str,
) -> PyResult<String> {
    let options = Options::parse(options)?;
    let part_options = options.part()?;
    let analyze = options.analyze(AnalyzeOptions::default())?;
    py.detach(|| {
        let part = load(&source, &part_options)?;
        let analysis = analyze_with(&part, &analyze);
        let doc = review_document(
            &part,
            &part.mesh.path,
            &analyze,
            analysis,
            alpha_t.map(f64::to_radians),
        );
        let html = part_report(&doc, &part.hull);
        sensorless::output::write_atomically(&output, |w| {
            std::io::Write::write_all(w, html.as_bytes())
        })
        .map_err(|e| {
            error(
                "io",
                format!("writing the report {}: {e}", output.display()),
            )
        })?;
        to_json(&doc)
    })
}

fn batch_options(options: &Options) -> PyResult<BatchOptions> {
    let mut batch = BatchOptions::new().part(options.part()?);
    if let Some(n) = options.jobs {
        let n = std::num::NonZeroUsize::new(n).ok_or_else(|| error("options", "jobs: 0"))?;
        batch = batch.jobs(n);
    }
    if let Some(s) = options.timeout_per_part {
        if !(s.is_finite() && s > 0.0) {
            return Err(error("options", format!("timeout_per_part: {s} s")));
        }
        batch = batch.timeout_per_part(std::time::Duration::from_secs_f64(s));
    }
    let analyze = options.analyze(batch.analyze.clone())?;
    Ok(batch
        .analyze(analyze)
        .recompute(options.recompute.unwrap_or(false)))
}

fn paths(inputs: &[String]) -> Vec<PathBuf> {
    inputs.iter().map(PathBuf::from).collect()
}

/// The CLI's `batch`: analyses every part under `inputs` into `output` (JSONL, the CLI's rows)
/// and returns the summary document. `mode` is `new`, `overwrite` or `resume`.
#[pyfunction]
fn batch(
    py: Python<'_>,
    inputs: Vec<String>,
    output: PathBuf,
    mode: &str,
    options: &str,
) -> PyResult<String> {
    let options = Options::parse(options)?;
    let batch = batch_options(&options)?;
    let mode = match mode {
        "new" => OpenMode::New,
        "overwrite" => OpenMode::Overwrite,
        "resume" => OpenMode::Resume,
        other => return Err(error("options", format!("mode: {other:?}"))),
    };
    py.detach(|| {
        let (mut jsonl, previous) =
            JsonlWriter::open(&output, mode).map_err(|e| error("batch", e))?;
        let batch = batch.already_done(previous.rows);
        let summary =
            run_batch(&paths(&inputs), &batch, &mut jsonl).map_err(|e| error("batch", e))?;
        to_json(&summary)
    })
}

/// What a batch over `inputs` into `output` still has to do, by the CLI's resume rule: the parts
/// to analyse (paths as their rows name them) and the lines of the earlier rows that are kept.
/// `output` need not exist.
#[pyfunction]
fn batch_pending(
    py: Python<'_>,
    inputs: Vec<String>,
    output: PathBuf,
    options: &str,
) -> PyResult<(Vec<String>, Vec<String>)> {
    let options = Options::parse(options)?;
    let batch = batch_options(&options)?;
    py.detach(|| {
        let earlier = if output.exists() {
            sensorless::batch::read_rows(&output)
                .map_err(|e| error("batch", e))?
                .rows
        } else {
            Vec::new()
        };
        let work = pending(&paths(&inputs), &batch.already_done(earlier))
            .map_err(|e| error("batch", e))?;
        let todo = work.todo.iter().map(|p| p.display().to_string()).collect();
        let kept = work.kept.iter().map(line).collect::<PyResult<_>>()?;
        Ok((todo, kept))
    })
}

fn line(row: &sensorless::batch::Row) -> PyResult<String> {
    String::from_utf8(row.to_line())
        .map(|s| s.trim_end().to_string())
        .map_err(|e| error("internal", e))
}

/// The batch rows of the given part files, one JSON line each, exactly as the CLI writes them
/// (the unit of work of a distributed batch).
#[pyfunction]
fn batch_rows(py: Python<'_>, parts: Vec<String>, options: &str) -> PyResult<Vec<String>> {
    let options = Options::parse(options)?;
    let batch = batch_options(&options)?;
    py.detach(|| {
        let mut rows = Vec::new();
        run_batch(&paths(&parts), &batch, &mut rows).map_err(|e| error("batch", e))?;
        rows.iter().map(line).collect()
    })
}

/// The summary document of the rows in a JSONL file (as `merge` prints it).
#[pyfunction]
fn batch_summary(py: Python<'_>, output: PathBuf) -> PyResult<String> {
    py.detach(|| {
        let rows = sensorless::batch::read_rows(&output)
            .map_err(|e| error("batch", e))?
            .rows;
        to_json(&BatchSummary::of_rows(&rows))
    })
}

/// The CLI's exclusive lock on a results file, held by a Python writer (the Ray batch) while it
/// writes: a CLI batch on the same file is refused meanwhile, and the other way round.
#[pyclass]
struct OutputLock {
    held: Option<sensorless::batch::OutputLock>,
}

#[pymethods]
impl OutputLock {
    /// Releases the lock (also when the object is dropped or the process dies).
    fn release(&mut self) {
        self.held = None;
    }
}

/// Takes the lock of results file `output`; `NativeError("batch", …)` while another writer has it.
#[pyfunction]
fn lock_output(output: PathBuf) -> PyResult<OutputLock> {
    let held = sensorless::batch::OutputLock::take(&output).map_err(|e| error("batch", e))?;
    Ok(OutputLock { held: Some(held) })
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NativeError", m.py().get_type::<NativeError>())?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(graph, m)?)?;
    m.add_function(wrap_pyfunction!(drops, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(margin, m)?)?;
    m.add_function(wrap_pyfunction!(export, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch_pending, m)?)?;
    m.add_function(wrap_pyfunction!(batch_rows, m)?)?;
    m.add_function(wrap_pyfunction!(batch_summary, m)?)?;
    m.add_function(wrap_pyfunction!(lock_output, m)?)?;
    m.add_class::<OutputLock>()?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
