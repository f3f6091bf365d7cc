//! The forging cell's demonstrations as CSV files: the one path behind
//! `umbra sim forging --demos N --out DIR` and `umbra learn --generate-forging N --out-demos DIR`,
//! so both write the same files (the cell's generator, the node library's CSV writer).

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use indicatif::{ProgressBar, ProgressStyle};
use umbra_cells::cells::forging::{ForgingConfig, generate_demonstrations};
use umbra_library::demo::write_demonstration_csv;

use crate::files::write_atomically;

/// Runs the forging cell `count` times (seeds `seed`, `seed + 1`, …) and writes each
/// demonstration to `directory/forging_SEED_III.csv` as soon as it is recorded, with a progress
/// bar on a terminal. Returns the files written and their sample counts.
pub fn write_forging_demonstrations(count: usize, seed: u64, config: &ForgingConfig, directory: &Path) -> Result<Vec<(PathBuf, usize)>> {
    std::fs::create_dir_all(directory).with_context(|| format!("cannot create {}", directory.display()))?;
    let bar = if std::io::stderr().is_terminal() { ProgressBar::new(count as u64) } else { ProgressBar::hidden() };
    if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len}") {
        bar.set_style(style);
    }
    bar.set_message("simulating the forging cell");
    let mut written = Vec::with_capacity(count);
    generate_demonstrations(count, seed, config, |_, demo| -> Result<()> {
        let path = directory.join(format!("{}.csv", demo.name));
        write_atomically(&path, write_demonstration_csv(&demo).as_bytes())?;
        written.push((path, demo.len()));
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    Ok(written)
}
