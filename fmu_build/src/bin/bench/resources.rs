//! Where the bench finds the packaged FMUs, and their resources directories extracted.

use crate::fmi::Which;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The workspace root.
pub fn project_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu_build lives inside the workspace")
        .to_path_buf()
}

/// Cargo's target directory (`$CARGO_TARGET_DIR`, else the workspace's `target`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| project_dir().join("target"))
}

/// The resources directories of the packaged FMUs, extracted under target/bench.
pub struct Resources {
    root: PathBuf,
}

impl Resources {
    pub fn extract(work: &Path) -> Result<Resources, String> {
        let root = work.join("fmu");
        for w in Which::ALL {
            let fmu = target_dir().join("fmu").join(format!("{}.fmu", w.name()));
            let file = std::fs::File::open(&fmu).map_err(|e| {
                format!(
                    "{}: {e}; package the FMUs first (cargo run --release -p fmu_build)",
                    fmu.display()
                )
            })?;
            let mut z =
                zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
            let dir = root.join(w.name()).join("resources");
            std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            for i in 0..z.len() {
                let mut f = z.by_index(i).map_err(|e| e.to_string())?;
                let Some(name) = f.enclosed_name() else {
                    continue;
                };
                let Ok(rel) = name.strip_prefix("resources") else {
                    continue;
                };
                if f.is_dir() || rel.as_os_str().is_empty() {
                    continue;
                }
                let mut bytes = vec![];
                f.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
                let dst = dir.join(rel);
                std::fs::write(&dst, bytes).map_err(|e| format!("{}: {e}", dst.display()))?;
            }
        }
        Ok(Resources { root })
    }

    pub fn dir(&self, w: Which) -> PathBuf {
        self.root.join(w.name()).join("resources")
    }
}
