//! Output folders written atomically: work goes into a hidden staging folder next to the
//! target, which is renamed into place only when everything is written. A failed or killed
//! command leaves the target as it was (at most a `.NAME.partial-PID` folder, removed on
//! the next try).

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::input::bad;

/// The file that marks a folder as written by fireswarm (and so safe to replace).
pub const MARKER: &str = ".fireswarm";

/// A staging folder that becomes `target` on [`Staging::commit`].
#[derive(Debug)]
pub struct Staging {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
    keep_on_failure: bool,
}

impl Staging {
    /// Checks that `target` may be (re)written and creates the staging folder. Refuses (as bad
    /// input) a target that is a file, or a non-empty folder that fireswarm did not write.
    pub fn begin(target: &Path, kind: &str) -> anyhow::Result<Self> {
        Self::begin_or_resume(target, kind, false).map(|(s, _)| s)
    }

    /// Like [`Staging::begin`]; with `resume`, the staging folder a killed run of this
    /// target left behind is taken over with its contents, and `true` says so.
    pub fn begin_or_resume(target: &Path, kind: &str, resume: bool) -> anyhow::Result<(Self, bool)> {
        if target.exists() {
            if !target.is_dir() {
                return Err(bad(format!("--out {}: exists and is not a folder", target.display())));
            }
            let empty = std::fs::read_dir(target)
                .with_context(|| format!("reading {}", target.display()))?
                .next()
                .is_none();
            if !empty && !target.join(MARKER).exists() {
                return Err(bad(format!(
                    "--out {}: a non-empty folder not written by fireswarm; refusing to replace it",
                    target.display()
                )));
            }
        }
        let name = target
            .file_name()
            .ok_or_else(|| bad(format!("--out {}: needs a folder name", target.display())))?
            .to_string_lossy()
            .into_owned();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).with_context(|| format!("creating {}", parent.display()))?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        // Leftovers of killed runs of this target: the newest is resumed if asked, the rest go.
        let prefix = format!(".{name}.partial-");
        let mut leftovers: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(&parent)
            .map(|entries| {
                entries
                    .flatten()
                    .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix) && e.path().is_dir())
                    .map(|e| {
                        (e.metadata().and_then(|m| m.modified()).unwrap_or(std::time::UNIX_EPOCH), e.path())
                    })
                    .collect()
            })
            .unwrap_or_default();
        leftovers.sort();
        let resumed = match leftovers.pop() {
            Some((_, newest)) if resume => {
                std::fs::rename(&newest, &staging)
                    .with_context(|| format!("taking over {}", newest.display()))?;
                true
            }
            Some((_, newest)) => {
                leftovers.push((std::time::UNIX_EPOCH, newest));
                false
            }
            None => false,
        };
        for (_, old) in leftovers {
            let _ = std::fs::remove_dir_all(old);
        }
        if !resumed {
            std::fs::create_dir_all(&staging).with_context(|| format!("creating {}", staging.display()))?;
            std::fs::write(staging.join(MARKER), format!("fireswarm {kind} folder\n"))?;
        }
        Ok((
            Self { target: target.to_path_buf(), staging, committed: false, keep_on_failure: false },
            resumed,
        ))
    }

    /// Keeps the staging folder if the command fails before [`Staging::commit`], so that a
    /// training run can be resumed from its checkpoints.
    pub fn keep_on_failure(&mut self) {
        self.keep_on_failure = true;
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves the staging folder onto the target, replacing an older fireswarm folder there.
    pub fn commit(mut self) -> anyhow::Result<PathBuf> {
        if self.target.exists() {
            // Not `.NAME.partial-*`: a crash right here must not leave a folder that looks
            // resumable.
            let name = self.target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let old = self.staging.with_file_name(format!(".{name}.replaced-{}", std::process::id()));
            std::fs::rename(&self.target, &old)
                .with_context(|| format!("moving the old {} aside", self.target.display()))?;
            std::fs::rename(&self.staging, &self.target)
                .with_context(|| format!("renaming into {}", self.target.display()))?;
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&self.staging, &self.target)
                .with_context(|| format!("renaming into {}", self.target.display()))?;
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        if self.keep_on_failure {
            eprintln!("kept {} for `--resume`", self.staging.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_replaces_an_old_run_and_drop_cleans_up() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("run");
        let s = Staging::begin(&target, "run").unwrap();
        std::fs::write(s.path().join("a"), "1").unwrap();
        s.commit().unwrap();
        let s = Staging::begin(&target, "run").unwrap();
        std::fs::write(s.path().join("b"), "2").unwrap();
        s.commit().unwrap();
        assert!(!target.join("a").exists() && target.join("b").exists());
        // An abandoned staging folder disappears and leaves the target alone.
        let s = Staging::begin(&target, "run").unwrap();
        let staging = s.path().to_path_buf();
        drop(s);
        assert!(!staging.exists() && target.join("b").exists());
        assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1);
    }

    #[test]
    fn refuses_foreign_folders_and_files() {
        let root = tempfile::tempdir().unwrap();
        std::fs::write(root.path().join("notes.txt"), "mine").unwrap();
        assert!(Staging::begin(root.path(), "run").is_err());
        assert!(Staging::begin(&root.path().join("notes.txt"), "run").is_err());
        assert!(root.path().join("notes.txt").exists());
    }
}
