//! # sensorless
//!
//! Tells whether, and how, a part can be put into one known pose **without sensors**: only by
//! pushing it with a flat jaw, squeezing it between parallel jaws and tipping it over an edge.
//!
//! Data flows one way, and a lower module never imports a higher one:
//!
//! ```text
//! output → mesh → mass, hull → thinning → pose → planar, tip → replay → lift → reach, impact, transfer, plan → margin, stability, simulation → batch, sweep → report
//! ```
//!
//! | module | concept |
//! |---|---|
//! | [`tolerance`] | numerical tolerances (floating-point ties) and physical ones (part, centre of mass) |
//! | [`deadline`] | cooperative deadlines for long computations, and the stages of an analysis |
//! | [`device`] | the feeder device: tilt range and model, accuracy, jaw friction, height, width and speed, command limits |
//! | [`output`] | files written whole: beside the destination, then renamed over it |
//! | [`mesh`] | reading STL/OBJ/OFF/PLY, welding, validating closed solids |
//! | [`shapes`] | the bundled parts with known answers, and their generator |
//! | [`mass`] | volume, centre of mass, inertia |
//! | [`hull`] | the convex hull as a polyhedron of merged planar faces |
//! | [`thinning`] | the points of a dense mesh that carry its hull to within a distance |
//! | [`pose`] | stable resting faces, table frames, quasi-static rolling, pose probabilities |
//! | [`planar`] | push and squeeze functions of a resting face, the paper's φ angles and Lemma |
//! | [`tip`] | transitional angles, the tilt rule (rolling or the paper's pivot, Eq. 2), tilt functions |
//! | [`replay`] | a concrete pose and one command of the device applied to it: the one replay of the mechanics |
//! | [`lift`] | when a push slides the part and when the jaw lifts it over its far edge: the lift friction of a pushed edge and of a plan |
//! | [`reach`] | the jaw's reach: whether the device's jaw is wide enough for the model's pushes and squeezes of a plan |
//! | [`impact`] | the jaw's impact: the kick speed above which a push may tip the part over, of a face and of a plan |
//! | [`transfer`] | the transference graph G_S(α_T), the Theorem, the paper's strategy |
//! | [`part`] | one part taken from a file through the geometric stages |
//! | [`plan`] | shortest sensorless plans: belief search, symmetry group, verification |
//! | [`margin`] | robustness margins of plans and criteria: linearised conic programs (Clarabel), Monte Carlo check |
//! | [`stability`] | verdict stability: the plan verdict re-derived on perturbed copies within the tolerances |
//! | [`simulation`] | the rigid-body simulator (rapier3d, f64): parts dropped, the dynamic resting-pose distribution |
//! | [`analysis`] | the commands' documents (JSON schema v2): `analyze`, `plan`, `graph`, `margin`, `drop`, `simulate`, `export` |
//! | [`batch`] | batch classification of part libraries: parallel runs, JSONL/CSV rows, summary |
//! | [`sweep`] | feeder-design sweeps: every candidate device on every part, per-design summary |
//! | [`report`] | human-readable views of the documents: plain text, and the HTML review reports of a part, a library and a sweep |
//!
//! Reference: *A New Practical Strategy to Localize a 3D Object without Sensors* (the "paper"; a copy
//! lives in `../shared/reference/`).

pub mod analysis;
pub mod batch;
pub mod deadline;
pub mod device;
pub mod hull;
pub mod impact;
pub mod lift;
pub mod margin;
pub mod mass;
pub mod mesh;
pub mod output;
pub mod part;
pub mod plan;
pub mod planar;
pub mod pose;
pub mod reach;
pub mod replay;
pub mod report;
pub mod shapes;
pub mod simulation;
pub mod stability;
pub mod sweep;
pub mod thinning;
pub mod tip;
pub mod tolerance;
pub mod transfer;

pub use deadline::Deadline;
pub use tolerance::Tolerances;

/// The hash maps of the hot loops (beliefs and pair closures of the plan search, the symmetry
/// search's vertex grid, replay caches): foldhash's fast hasher with a fixed seed, several times
/// faster than the standard SipHash on these small keys and deterministic from run to run. SipHash's
/// keyed randomness protects against keys chosen by an adversary, which no input here is.
pub(crate) type FastMap<K, V> = std::collections::HashMap<K, V, foldhash::fast::FixedState>;

/// The set counterpart of [`FastMap`].
pub(crate) type FastSet<K> = std::collections::HashSet<K, foldhash::fast::FixedState>;
