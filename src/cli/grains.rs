//! `brittle grains`

use std::path::PathBuf;

use clap::Args;

use crate::config::RunConfig;
use crate::error::{Error, Result};
use crate::outputs::grainmap::write_grains;
use crate::sample::Sample;

/// Arguments of `brittle grains`.
#[derive(Args, Debug)]
pub struct GrainsArgs {
    /// JSON run config file (the same as `brittle run` reads).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one dotted key, e.g. `--set microstructure.grains.radius=15`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// Builds the sample of the config (growing or reading its grains) and writes the map.
pub fn grains(args: GrainsArgs) -> Result<()> {
    let text = super::read_config(args.config.as_deref())?;
    crate::config::check_keys_once(&args.set, "--set")?;
    let config = RunConfig::from_json_with_overrides(text.as_deref(), &args.set)?;
    if !config.microstructure.grains.enabled() {
        return Err(Error::config(
            "microstructure.grains.radius",
            "is required by `brittle grains` (a target mean radius >= 1 in units of r0), or give microstructure.grains.map",
        ));
    }
    let sample = Sample::build(&config)?;
    let g = write_grains(&args.out, &sample)?;
    println!(
        "{} grains, mean radius R = {:.3} r0{}, mean area {:.1} r0^2, {} GB bonds{}; {:.3} s. Outputs in {}",
        g.n_grains,
        g.radius,
        g.target_radius.map_or(String::new(), |t| format!(" (target {t})")),
        g.mean_area,
        g.n_gb_bonds,
        g.mc_steps.map_or(String::new(), |m| format!(", {m:.1} MCS")),
        g.wall_seconds,
        args.out.display()
    );
    Ok(())
}
