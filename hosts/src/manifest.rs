//! What a host announces about itself: the hash of every file whose contents
//! must agree between hosts (the `.fsm` dialogs and the CAN frame map).
//!
//! Two hosts that compiled different dialogs would exchange events the other
//! side does not know, or know under another meaning; two hosts with different
//! frame maps would misread each other's CAN traffic. A [`Manifest`] names
//! each such file by its path relative to the workspace root and holds its
//! SHA-256; [`Manifest::digest`] folds the whole manifest into one hash that a
//! host can carry in its liveliness key, and [`Manifest::differences`] names
//! the files that differ when two digests do not agree.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// The files of the rig that every host must agree on, relative to the
/// workspace root: the supervisors' dialogs and the CAN frame map.
pub const RIG_FILES: &[&str] = &[
    "machines/fsm/calibrate.fsm",
    "machines/fsm/grabber.fsm",
    "machines/fsm/operator.fsm",
    "machines/fsm/teleop.fsm",
    "machines/fsm/tracker.fsm",
    "machines/fsm/view.fsm",
    "machines/fsm/world.fsm",
    "drivers/src/can/map.rs",
];

/// File name -> lowercase hex SHA-256 of its contents.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    files: BTreeMap<String, String>,
}

/// A file that two manifests do not agree on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Difference {
    pub file: String,
    /// Our hash, `None` when we do not have the file.
    pub ours: Option<String>,
    /// Their hash, `None` when they do not have the file.
    pub theirs: Option<String>,
}

impl fmt::Display for Difference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.ours, &self.theirs) {
            (Some(ours), Some(theirs)) => write!(
                f,
                "`{}` differs (sha256 {} here, {} there)",
                self.file,
                short(ours),
                short(theirs)
            ),
            (Some(_), None) => write!(f, "`{}` is missing there", self.file),
            (None, _) => write!(f, "`{}` is missing here", self.file),
        }
    }
}

fn short(hash: &str) -> &str {
    &hash[..hash.len().min(12)]
}

/// A manifest file could not be read.
#[derive(Debug, thiserror::Error)]
#[error("cannot read manifest file `{}`: {source}", path.display())]
pub struct ManifestError {
    pub path: PathBuf,
    pub source: std::io::Error,
}

impl Manifest {
    /// An empty manifest.
    pub fn new() -> Self {
        Manifest::default()
    }

    /// Add `name` with `contents` (replacing an earlier entry of that name).
    pub fn add(&mut self, name: impl Into<String>, contents: &[u8]) -> &mut Self {
        self.files
            .insert(name.into(), hex(&Sha256::digest(contents)));
        self
    }

    /// The manifest of `files` (paths relative to `root`), read from disk.
    pub fn from_files<S: AsRef<str>>(root: &Path, files: &[S]) -> Result<Self, ManifestError> {
        let mut manifest = Manifest::new();
        for name in files {
            let path = root.join(name.as_ref());
            let contents = std::fs::read(&path).map_err(|source| ManifestError { path, source })?;
            manifest.add(name.as_ref(), &contents);
        }
        Ok(manifest)
    }

    /// The rig's manifest ([`RIG_FILES`]) under the workspace `root`.
    pub fn rig(root: &Path) -> Result<Self, ManifestError> {
        Manifest::from_files(root, RIG_FILES)
    }

    /// The files and their hashes, sorted by name.
    pub fn files(&self) -> impl Iterator<Item = (&str, &str)> {
        self.files.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }

    /// One hash over every entry (names and hashes, in name order): equal
    /// digests mean equal manifests. 16 hex digits: a key chunk, not a proof.
    pub fn digest(&self) -> String {
        let mut hasher = Sha256::new();
        for (name, hash) in &self.files {
            hasher.update(name.as_bytes());
            hasher.update([0]);
            hasher.update(hash.as_bytes());
            hasher.update([0]);
        }
        hex(&hasher.finalize()[..8])
    }

    /// Every file the two manifests disagree on, in name order.
    pub fn differences(&self, theirs: &Manifest) -> Vec<Difference> {
        let names: std::collections::BTreeSet<&String> =
            self.files.keys().chain(theirs.files.keys()).collect();
        names
            .into_iter()
            .filter_map(|name| {
                let ours = self.files.get(name);
                let other = theirs.files.get(name);
                (ours != other).then(|| Difference {
                    file: name.clone(),
                    ours: ours.cloned(),
                    theirs: other.cloned(),
                })
            })
            .collect()
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two() -> Manifest {
        let mut m = Manifest::new();
        m.add("machines/fsm/teleop.fsm", b"Idle:\n")
            .add("drivers/src/can/map.rs", b"map");
        m
    }

    #[test]
    fn equal_contents_give_equal_digests() {
        assert_eq!(two().digest(), two().digest());
        assert!(two().differences(&two()).is_empty());
    }

    #[test]
    fn a_changed_file_is_named() {
        let mut other = two();
        other.add("machines/fsm/teleop.fsm", b"Idle:\n(--) Go -> Idle\n");
        assert_ne!(two().digest(), other.digest());
        let diff = two().differences(&other);
        assert_eq!(diff.len(), 1);
        assert_eq!(diff[0].file, "machines/fsm/teleop.fsm");
        assert!(
            diff[0]
                .to_string()
                .contains("`machines/fsm/teleop.fsm` differs")
        );
    }

    #[test]
    fn a_missing_file_is_named_on_the_right_side() {
        let mut fewer = Manifest::new();
        fewer.add("machines/fsm/teleop.fsm", b"Idle:\n");
        let diff = two().differences(&fewer);
        assert_eq!(diff.len(), 1);
        assert_eq!(
            diff[0].to_string(),
            "`drivers/src/can/map.rs` is missing there"
        );
        assert_eq!(
            fewer.differences(&two())[0].to_string(),
            "`drivers/src/can/map.rs` is missing here"
        );
    }

    #[test]
    fn the_rig_files_load_from_the_workspace() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let rig = Manifest::rig(&root).unwrap();
        assert_eq!(rig.files().count(), RIG_FILES.len());
    }

    #[test]
    fn an_unreadable_file_is_named() {
        let err = Manifest::from_files(Path::new("/nonexistent"), &["a.fsm"]).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/a.fsm"), "{err}");
    }
}
