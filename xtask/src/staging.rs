//! A task's output folder: its files are staged by name with
//! [`qosnav::output::Outputs`] before the run and moved into place together
//! at the end (docs/model.md §7, Outputs).

use qosnav::output::{Inputs, OutputError, Outputs, Staged};
use std::path::{Path, PathBuf};

#[derive(Debug)]
pub struct Staging {
    outputs: Outputs,
    files: Vec<(String, Staged)>,
    dir: PathBuf,
}

impl Staging {
    /// Creates `dir` if needed and stages `names` in it. A name may hold a
    /// folder (`warehouse/fleet.csv`): it is made too, and removed again
    /// while empty if nothing is committed.
    pub fn new(dir: &Path, names: &[impl AsRef<str>]) -> Result<Self, OutputError> {
        let mut outputs = Outputs::new();
        outputs.create_dir_all(dir)?;
        let mut files = Vec::with_capacity(names.len());
        for name in names {
            let name = name.as_ref();
            let target = dir.join(name);
            if let Some(folder) = target.parent().filter(|&p| p != dir) {
                outputs.create_dir_all(folder)?;
            }
            files.push((name.to_string(), outputs.stage(&target)?));
        }
        Ok(Self {
            outputs,
            files,
            dir: dir.to_path_buf(),
        })
    }

    /// Refuses the folder when one of its files would replace one of
    /// `inputs` (the task's scenario, a merge's shards): one line naming
    /// `--out` (docs/model.md §7, Outputs). Nothing is written yet, and the
    /// staging goes with `self`.
    pub fn refuse_inputs(self, inputs: &Inputs) -> Result<Self, OutputError> {
        for (name, _) in &self.files {
            inputs.check("--out", &self.dir.join(name))?;
        }
        Ok(self)
    }

    fn staged(&self, name: &str) -> Result<&Staged, String> {
        self.files
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, s)| s)
            .ok_or_else(|| format!("{name} is not among the outputs"))
    }

    /// Where to write the output `name` until the commit.
    pub fn path(&self, name: &str) -> Result<&Path, String> {
        Ok(self.staged(name)?.path())
    }

    /// Writes `text` as the output `name`.
    pub fn write(&self, name: &str, text: &str) -> Result<(), Box<dyn std::error::Error>> {
        self.write_bytes(name, text.as_bytes())
    }

    /// Writes `bytes` as the output `name`.
    pub fn write_bytes(&self, name: &str, bytes: &[u8]) -> Result<(), Box<dyn std::error::Error>> {
        Ok(self.staged(name)?.write(|w| w.write_all(bytes))?)
    }

    /// Moves every file into place.
    pub fn commit(self) -> Result<(), OutputError> {
        self.outputs.commit()
    }
}
