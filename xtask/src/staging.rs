//! Outputs are written into a staging directory inside the output directory
//! and moved into place only when all of them are complete, so a failed run
//! leaves no half-written file behind.

use std::path::{Path, PathBuf};

pub struct Staging {
    dir: tempfile::TempDir,
    out: PathBuf,
}

impl Staging {
    pub fn new(out: &Path) -> Result<Self, String> {
        std::fs::create_dir_all(out)
            .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
        let dir = tempfile::Builder::new()
            .prefix(".staging-")
            .tempdir_in(out)
            .map_err(|e| format!("cannot write into {}: {e}", out.display()))?;
        Ok(Self {
            dir,
            out: out.to_path_buf(),
        })
    }

    /// Where to write the files.
    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Moves `names` into the output directory; the staging directory goes.
    pub fn commit(self, names: &[&str]) -> Result<(), String> {
        for name in names {
            std::fs::rename(self.dir.path().join(name), self.out.join(name))
                .map_err(|e| format!("cannot move {name} into {}: {e}", self.out.display()))?;
        }
        Ok(())
    }
}
