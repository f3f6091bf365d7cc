//! `fuzz-seeds DIR`: writes every target's seeds (from `assets/` and `../shared/testdata`) into
//! `DIR/TARGET/`, the read-only seed corpus `scripts/fuzz.sh` hands to libFuzzer.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use umbra_fuzz::{TARGETS, seed_inputs};

fn main() -> Result<()> {
    let Some(out) = std::env::args_os().nth(1).map(PathBuf::from) else { bail!("usage: fuzz-seeds DIR") };
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/testdata");
    let shared = shared.is_dir().then_some(shared);
    for (name, _) in TARGETS {
        let dir = out.join(name);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for (index, (_, bytes)) in seed_inputs(name, shared.as_deref()).into_iter().enumerate() {
            let path = dir.join(format!("seed-{index:04}"));
            std::fs::write(&path, bytes).with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    Ok(())
}
