//! AMMR's main files from `ANYSCRIPT_CORPUS`, analysed as AnyBody would find them: the
//! repository linked into an install folder as `AMMR`, named by `ANYBODY_PATH_INSTALLDIR`.

use std::path::{Path, PathBuf};

use engine::analysis::{Analysis, AnalysisOptions, analyze};
use engine::source::normalize_path;

use crate::common::Disk;

/// The corpus's `AnyBody+ammr` folder; `None` (saying why) without `ANYSCRIPT_CORPUS`.
pub fn ammr_folder() -> Option<PathBuf> {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS") else {
        eprintln!("ANYSCRIPT_CORPUS is not set: the AMMR models are skipped");
        return None;
    };
    let ammr = PathBuf::from(corpus).join("AnyBody+ammr");
    if !ammr.is_dir() {
        eprintln!(
            "{} is not a folder: the AMMR models are skipped",
            ammr.display()
        );
        return None;
    }
    Some(ammr)
}

/// An install folder (under the system's temporary folder, made once per process) that holds
/// `AMMR` as a link to `ammr`.
fn install_folder(ammr: &Path) -> std::io::Result<PathBuf> {
    let install = std::env::temp_dir().join(format!("anyscript-ammr-{}", std::process::id()));
    let link = install.join("AMMR");
    if !link.exists() {
        std::fs::create_dir_all(&install)?;
        #[cfg(unix)]
        std::os::unix::fs::symlink(ammr, &link)?;
        #[cfg(windows)]
        std::os::windows::fs::symlink_dir(ammr, &link)?;
    }
    Ok(install)
}

fn engine_path(path: &Path) -> String {
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    normalize_path(&canonical.display().to_string())
}

/// The analysis of the AMMR main file at `relative` (to the AMMR folder).
pub fn analyse(ammr: &Path, relative: &str) -> Result<Analysis, String> {
    let install = install_folder(ammr).map_err(|e| format!("install folder: {e}"))?;
    let mut options = AnalysisOptions::default();
    options
        .preprocess
        .paths
        .push(("ANYBODY_PATH_INSTALLDIR".to_owned(), engine_path(&install)));
    let main = ammr.join(relative);
    if !main.is_file() {
        return Err(format!("{} does not exist", main.display()));
    }
    let analysis = analyze(&Disk, &engine_path(&main), &options);
    match analysis.error_count() {
        0 => Ok(analysis),
        errors => Err(format!("{relative} loads with {errors} errors")),
    }
}

/// Removes the install folder of this process.
pub fn clean_up() {
    let install = std::env::temp_dir().join(format!("anyscript-ammr-{}", std::process::id()));
    let _ = std::fs::remove_file(install.join("AMMR"));
    let _ = std::fs::remove_dir(&install);
}
