//! The ledger of files committed below each open output folder: [`crate::AtomicFile::commit`]
//! notes every file it renames into place, and an [`crate::OutputDir`] takes the list of its
//! folder's files for the manifest.

use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// Files committed below each open output folder, by folder.
static WRITTEN: Mutex<Vec<(PathBuf, BTreeSet<String>)>> = Mutex::new(Vec::new());

fn written() -> MutexGuard<'static, Vec<(PathBuf, BTreeSet<String>)>> {
    WRITTEN.lock().unwrap_or_else(PoisonError::into_inner)
}

/// `path` relative to `root` with `/` separators, when it lies below `root` (no `..`).
pub(crate) fn relative(root: &Path, path: &Path) -> Option<String> {
    let rest = path.strip_prefix(root).ok()?;
    let mut parts = Vec::new();
    for c in rest.components() {
        match c {
            Component::Normal(p) => parts.push(p.to_string_lossy().into_owned()),
            Component::CurDir => {}
            _ => return None,
        }
    }
    (!parts.is_empty()).then(|| parts.join("/"))
}

/// Starts the list of `root`'s files (empty).
pub(crate) fn open(root: &Path) {
    written().push((root.to_path_buf(), BTreeSet::new()));
}

/// Records a committed file in each open folder that holds it.
pub(crate) fn note_written(path: &Path) {
    for (root, files) in written().iter_mut() {
        if let Some(rel) = relative(root, path) {
            files.insert(rel);
        }
    }
}

/// The files committed below `root` since [`open`] (relative, `/`-separated), and forgets
/// the folder.
pub(crate) fn take(root: &Path) -> BTreeSet<String> {
    let mut w = written();
    match w.iter().position(|(r, _)| r == root) {
        Some(i) => w.remove(i).1,
        None => BTreeSet::new(),
    }
}
