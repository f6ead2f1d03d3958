//! Fire histories computed once (issue 41): inside a process every request for the same fire
//! shares one history (the runs of a comparison flying a suite, `eval` at several fleet
//! sizes), and on disk each is kept under its content's hash, so a second `compare --suite`
//! or `eval --suite` on the same suite computes none.
//!
//! The key is the SHA-256 of the fire as the solver takes it (grid, spread, shifts, fuels,
//! ignitions, numerics, or an arrival raster's values), the snapshot times, and a
//! fingerprint of the fire crate's sources: a changed solver never reads an old history. A
//! history read back is the computed one to the bit ([`FireHistory::to_bytes`]). Files are
//! written whole (a temporary file, then a rename) and checked (CRC-32C) when read; a damaged
//! or foreign one is recomputed and replaced.
//!
//! The folder: `FIRESWARM_CACHE_DIR` (empty: no disk cache), else `$XDG_CACHE_HOME/fireswarm`
//! or `~/.cache/fireswarm`; fires go under `fires/FINGERPRINT/`. Each history is a few MB (a
//! drawn fire's 61 snapshots: about 3.5 MB). The folder keeps one solver version: the first
//! history a process writes removes the folders of other fingerprints, whose fires no build of
//! this source would read.

use std::{
    collections::HashMap,
    path::{Path, PathBuf},
    sync::{
        atomic::{AtomicUsize, Ordering},
        Arc, Mutex, OnceLock,
    },
};

use fireswarm_fire::{FireHistory, FireModel, SOURCE_FINGERPRINT};
use fireswarm_sim::Scenario;
use sha2::{Digest, Sha256};

/// The first bytes of a cache file, before its CRC-32C and the history's bytes.
const MAGIC: &[u8; 8] = b"FSCACHE1";

/// Shared histories, in memory and on disk.
#[derive(Debug)]
pub struct FireCache {
    dir: Option<PathBuf>,
    memory: Mutex<HashMap<String, Arc<OnceLock<Arc<FireHistory>>>>>,
    computed: AtomicUsize,
    read: AtomicUsize,
    /// Set once this cache has removed other solver versions' folders.
    pruned: OnceLock<()>,
}

impl FireCache {
    /// A cache whose files live in `dir` (`None`: in memory only).
    pub fn at(dir: Option<PathBuf>) -> Self {
        Self {
            dir,
            memory: Mutex::default(),
            computed: AtomicUsize::new(0),
            read: AtomicUsize::new(0),
            pruned: OnceLock::new(),
        }
    }

    /// The process's cache, in the folder the environment names (see the module docs).
    pub fn global() -> &'static Self {
        static GLOBAL: OnceLock<FireCache> = OnceLock::new();
        GLOBAL.get_or_init(|| Self::at(default_dir()))
    }

    /// Where the files go, if anywhere.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// The fire history of `scenario`: shared if this process has it, read if the disk has
    /// it, else computed (and written there).
    pub fn history(&self, scenario: &Scenario) -> Arc<FireHistory> {
        self.history_with_progress(scenario, &mut |_| {})
    }

    /// [`Self::history`], reporting a computation's progress (0 to 1) to `progress`.
    pub fn history_with_progress(
        &self,
        scenario: &Scenario,
        progress: &mut dyn FnMut(f64),
    ) -> Arc<FireHistory> {
        let times = scenario.history_times();
        let key = key(&scenario.fire, &times);
        let slot = self.memory.lock().expect("the cache's map").entry(key.clone()).or_default().clone();
        slot.get_or_init(|| {
            let path = self
                .dir
                .as_ref()
                .map(|d| d.join("fires").join(SOURCE_FINGERPRINT).join(format!("{key}.fire")));
            if let Some(history) = path.as_deref().and_then(read) {
                self.read.fetch_add(1, Ordering::Relaxed);
                return Arc::new(history);
            }
            let history = FireHistory::compute(&scenario.fire, &times, progress);
            self.computed.fetch_add(1, Ordering::Relaxed);
            if let Some(path) = path {
                self.pruned.get_or_init(|| self.prune());
                // A cache that cannot be written costs the next run a computation, nothing more.
                if let Err(e) = write(&path, &history) {
                    eprintln!("fire cache: could not write {}: {e}", path.display());
                }
            }
            Arc::new(history)
        })
        .clone()
    }

    /// Removes what other solver versions left under `fires/` (best effort: a file in use
    /// elsewhere stays).
    fn prune(&self) {
        let Some(fires) = self.dir.as_ref().map(|d| d.join("fires")) else { return };
        for entry in std::fs::read_dir(&fires).into_iter().flatten().flatten() {
            if entry.file_name() != SOURCE_FINGERPRINT {
                let path = entry.path();
                let _ =
                    if path.is_dir() { std::fs::remove_dir_all(&path) } else { std::fs::remove_file(&path) };
            }
        }
    }

    /// Fires this cache computed, and read from disk, so far.
    pub fn counts(&self) -> (usize, usize) {
        (self.computed.load(Ordering::Relaxed), self.read.load(Ordering::Relaxed))
    }
}

fn default_dir() -> Option<PathBuf> {
    match std::env::var_os("FIRESWARM_CACHE_DIR") {
        Some(dir) if dir.is_empty() => None,
        Some(dir) => Some(dir.into()),
        None => std::env::var_os("XDG_CACHE_HOME")
            .filter(|d| !d.is_empty())
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
            .map(|d| d.join("fireswarm")),
    }
}

/// The cache key of `model` stored at `times`.
fn key(model: &FireModel, times: &[f64]) -> String {
    let mut hash = Sha256::new();
    hash.update(b"fireswarm fire history\n");
    hash.update(SOURCE_FINGERPRINT.as_bytes());
    // Debug prints every field, floats in their shortest exact form; an arrival raster's
    // path is left out (its values are in), so the same raster anywhere is the same fire.
    let model = match model {
        FireModel::Arrival { grid, arrival_s, .. } => format!("arrival {grid:?} {arrival_s:?}"),
        simulated => format!("{simulated:?}"),
    };
    hash.update(model.as_bytes());
    hash.update(format!("{times:?}").as_bytes());
    hash.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn read(path: &Path) -> Option<FireHistory> {
    let bytes = std::fs::read(path).ok()?;
    let history = (bytes.len() > 12 && &bytes[..8] == MAGIC)
        .then(|| u32::from_le_bytes(bytes[8..12].try_into().expect("four bytes")))
        .filter(|&crc| crc == crc32c::crc32c(&bytes[12..]))
        .and_then(|_| FireHistory::from_bytes(&bytes[12..]));
    if history.is_none() {
        eprintln!(
            "fire cache: {} is damaged or of another version; computing the fire again",
            path.display()
        );
    }
    history
}

fn write(path: &Path, history: &FireHistory) -> std::io::Result<()> {
    let body = history.to_bytes();
    let mut bytes = Vec::with_capacity(body.len() + 12);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
    bytes.extend_from_slice(&body);
    std::fs::create_dir_all(path.parent().expect("a file in a folder"))?;
    // A name of this process's own: two processes that compute the same fire each write
    // their own file and the last rename wins (the same bytes).
    let tmp = path.with_extension(format!("{}.tmp", std::process::id()));
    std::fs::write(&tmp, &bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(set: &[&str]) -> Scenario {
        let mut all = vec!["fire.nx=120", "fire.ny=120", "fire.cell_m=20.0", "env.duration_s=60.0"];
        all.extend_from_slice(set);
        Scenario::load("paper-3uav", &all.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn a_fire_is_computed_once_then_shared_then_read_back_to_the_bit() {
        let dir = tempfile::tempdir().unwrap();
        let s = scenario(&[]);
        let first = FireCache::at(Some(dir.path().into()));
        let a = first.history(&s);
        let b = first.history(&s);
        assert!(Arc::ptr_eq(&a, &b), "one history in a process");
        assert_eq!(first.counts(), (1, 0));
        // Another process (a new cache on the same folder) reads it.
        let second = FireCache::at(Some(dir.path().into()));
        let c = second.history(&s);
        assert_eq!(second.counts(), (0, 1));
        assert_eq!(c.to_bytes(), a.to_bytes());
        assert_eq!(c.sample(700.0, 1100.0, 330.0), a.sample(700.0, 1100.0, 330.0));
        // Another fire is another key.
        second.history(&scenario(&["fire.spread.wind_deg=100.0"]));
        assert_eq!(second.counts(), (1, 1));
    }

    #[test]
    fn a_damaged_file_is_computed_again_and_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let s = scenario(&[]);
        let good = FireCache::at(Some(dir.path().into())).history(&s);
        let fires = dir.path().join("fires").join(SOURCE_FINGERPRINT);
        let file = std::fs::read_dir(&fires).unwrap().next().unwrap().unwrap().path();
        let mut bytes = std::fs::read(&file).unwrap();
        let middle = bytes.len() / 2;
        bytes[middle] ^= 1;
        std::fs::write(&file, &bytes).unwrap();
        let cache = FireCache::at(Some(dir.path().into()));
        assert_eq!(cache.history(&s).to_bytes(), good.to_bytes());
        assert_eq!(cache.counts(), (1, 0));
        assert_eq!(FireCache::at(Some(dir.path().into())).history(&s).to_bytes(), good.to_bytes());
        // No temporary file is left beside it.
        assert_eq!(std::fs::read_dir(&fires).unwrap().count(), 1);
    }

    #[test]
    fn another_solver_versions_fires_go_when_this_one_writes() {
        let dir = tempfile::tempdir().unwrap();
        let old = dir.path().join("fires").join("0123456789abcdef");
        std::fs::create_dir_all(&old).unwrap();
        std::fs::write(old.join("x.fire"), b"FSCACHE1").unwrap();
        let cache = FireCache::at(Some(dir.path().into()));
        cache.history(&scenario(&[]));
        let left: Vec<_> =
            std::fs::read_dir(dir.path().join("fires")).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, [SOURCE_FINGERPRINT]);
    }
}
