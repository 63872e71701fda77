//! The output folder of a long run: a new run never overwrites or mixes
//! with another run's files unless asked to, `--overwrite` clears only the
//! files such a run writes, and Ctrl-C stops a run between two steps so
//! that what it did is still written.

#![allow(dead_code)]

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

/// How a run treats the files already in its folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FolderUse {
    /// A new run: the folder must hold none of a run's files.
    New,
    /// A new run that first deletes the files a run writes (and no others).
    Overwrite,
    /// A run resumed from the folder's checkpoint: its files stay.
    Resume,
}

/// Prepares `dir` for a run whose files are those `is_run_file` accepts
/// (by file name): creates it, and refuses a new run into a folder that
/// holds such files, or deletes them first with [`FolderUse::Overwrite`].
/// Files the predicate does not claim are never touched.
pub fn prepare(
    dir: &Path,
    usage: FolderUse,
    is_run_file: impl Fn(&str) -> bool,
) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut own = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))? {
        let entry = entry.map_err(|e| format!("{}: {e}", dir.display()))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.path().is_file() && is_run_file(&name) {
            own.push(entry.path());
        }
    }
    own.sort();
    match usage {
        FolderUse::Resume => {}
        FolderUse::New if !own.is_empty() => {
            return Err(format!(
                "{} holds another run's files ({} of them, e.g. {}): give another --out, \
                 --resume to continue that run, or --overwrite to delete its files first",
                dir.display(),
                own.len(),
                own[0].file_name().unwrap_or_default().to_string_lossy()
            )
            .into())
        }
        FolderUse::New => {}
        FolderUse::Overwrite => {
            for p in &own {
                std::fs::remove_file(p).map_err(|e| format!("{}: {e}", p.display()))?;
            }
        }
    }
    Ok(())
}

/// Whether Ctrl-C has been pressed since [`watch_interrupt`]; the first
/// press asks the run to stop after the current step, a second one ends
/// the process at once.
pub fn interrupted() -> bool {
    flag().load(Ordering::Relaxed)
}

fn flag() -> &'static AtomicBool {
    static FLAG: OnceLock<AtomicBool> = OnceLock::new();
    FLAG.get_or_init(|| AtomicBool::new(false))
}

/// Installs the Ctrl-C handler behind [`interrupted`] (once; later calls
/// do nothing).
pub fn watch_interrupt() {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        let installed = ctrlc::set_handler(|| {
            if flag().swap(true, Ordering::Relaxed) {
                std::process::exit(130);
            }
            eprintln!("\ninterrupted: stopping after this step and writing what the run did");
        });
        if let Err(e) = installed {
            eprintln!("warning: Ctrl-C will end the run without its results ({e})");
        }
    });
}
