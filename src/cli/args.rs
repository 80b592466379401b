//! Raw command-line arguments (clap) and their validation into library options.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use nalgebra::Point3;

use sensorless::mesh::{Units, UnitsChoice};
use sensorless::part::PartOptions;
use sensorless::Tolerances;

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
}

#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    pub part: PartArgs,
    /// Emit one JSON document (schema in docs/schema.md) instead of the summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Target folder; the shapes go into DIR/bundled.
    pub dir: PathBuf,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum UnitsArg {
    M,
    Mm,
    In,
    Auto,
}

/// Options shared by every command that reads a part.
#[derive(Debug, Args)]
pub struct PartArgs {
    /// Mesh file: STL, OBJ, OFF or PLY.
    pub path: PathBuf,
    /// Units of the file's coordinates (default: as in the file, reported as such).
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Centre of mass X,Y,Z in file coordinates, overriding the uniform-density centroid.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub com: Option<String>,
    /// Coplanarity distance for merging hull triangles, relative to the part's diagonal.
    #[arg(long, value_name = "REL")]
    pub coplanar_distance: Option<f64>,
    /// Coplanarity angle for merging hull triangles, radians.
    #[arg(long, value_name = "RAD")]
    pub coplanar_angle: Option<f64>,
    /// Band around an edge in which the projected centre of mass is marginal, relative to the diagonal.
    #[arg(long, value_name = "REL")]
    pub marginal: Option<f64>,
}

impl PartArgs {
    /// Validates the raw arguments into library options.
    pub fn options(&self) -> Result<PartOptions> {
        let units = match self.units {
            None => UnitsChoice::AsInFile,
            Some(UnitsArg::M) => UnitsChoice::Declared(Units::M),
            Some(UnitsArg::Mm) => UnitsChoice::Declared(Units::Mm),
            Some(UnitsArg::In) => UnitsChoice::Declared(Units::In),
            Some(UnitsArg::Auto) => UnitsChoice::Auto,
        };
        let com = self.com.as_deref().map(parse_point).transpose()?;
        let mut tolerances = Tolerances::default();
        if let Some(v) = self.coplanar_distance {
            tolerances.coplanar_distance = v;
        }
        if let Some(v) = self.coplanar_angle {
            tolerances.coplanar_angle = v;
        }
        if let Some(v) = self.marginal {
            tolerances.marginal = v;
        }
        if let Err(e) = tolerances.validate() {
            bail!(e);
        }
        Ok(PartOptions {
            units,
            com,
            tolerances,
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
