//! Tables (CSV) and figures (PNG and SVG) of a simulation, written atomically.

pub mod analysis;
pub mod audio;
pub mod batch;
pub mod figures;
pub mod tables;

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The temporary name an output is written under before it is renamed into place. It keeps the
/// extension (encoders pick the format from it) and names the process, so that writers in
/// several processes (the tasks of a Slurm array rewriting a batch's report) never share one.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".partial.{}.{name}", std::process::id()))
}

/// Moves a finished temporary file into place.
pub fn commit(tmp: &Path, path: &Path) -> Result<()> {
    std::fs::rename(tmp, path).map_err(|source| Error::Write {
        path: path.display().to_string(),
        source,
    })
}

/// Writes `path` through a temporary file, so that an interrupted run never leaves a half-written
/// file under the final name.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        write(&mut f)?;
        use std::io::Write;
        f.flush()
    })();
    if let Err(source) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::Write {
            path: path.display().to_string(),
            source,
        });
    }
    commit(&tmp, path)
}

/// Creates the output directory, with a message that says what to do when it cannot.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Write {
        path: format!(
            "{} (the output directory; choose another with --out)",
            dir.display()
        ),
        source,
    })
}
