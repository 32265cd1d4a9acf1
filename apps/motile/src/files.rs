//! Files and directories named on the command line: creating the output directory, removing
//! a stale output.

use std::path::Path;

use crate::report::CliResult;

/// Creates the directory `dir` and its parents (nothing to do if it exists).
///
/// # Errors
/// A message naming `dir`; when `dir` or one of its parents exists but is a file, the message
/// says so (`x.txt exists and is not a directory`) rather than the system's `File exists`.
pub fn create_dir(dir: &Path) -> CliResult {
    std::fs::create_dir_all(dir).map_err(|e| {
        let file = dir
            .ancestors()
            .filter(|a| !a.as_os_str().is_empty())
            .find(|a| std::fs::metadata(a).is_ok_and(|m| !m.is_dir()));
        match file {
            Some(f) if f == dir => format!(
                "cannot create directory {}: it exists and is not a directory",
                dir.display()
            )
            .into(),
            Some(f) => format!(
                "cannot create directory {}: {} exists and is not a directory",
                dir.display(),
                f.display()
            )
            .into(),
            None => format!("cannot create directory {}: {e}", dir.display()).into(),
        }
    })
}

/// Removes `file`, an output of an earlier run that this run does not write (nothing to do if
/// there is none).
///
/// # Errors
/// `cannot remove FILE: …`.
pub fn remove_stale(file: &Path) -> CliResult {
    match std::fs::remove_file(file) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(format!("cannot remove {}: {e}", file.display()).into()),
    }
}
