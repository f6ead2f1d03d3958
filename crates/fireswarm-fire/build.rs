//! Fingerprints this crate's sources (`FIRESWARM_FIRE_SOURCE`): a fire history cached on disk
//! is keyed by it, so that any change to the solver or the stored form invalidates the cache.

use std::{fs, path::Path};

fn visit(dir: &Path, files: &mut Vec<std::path::PathBuf>) {
    for entry in fs::read_dir(dir).expect("src/ is readable").flatten() {
        let path = entry.path();
        if path.is_dir() {
            visit(&path, files);
        } else {
            files.push(path);
        }
    }
}

fn main() {
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    let mut files = Vec::new();
    visit(Path::new("src"), &mut files);
    files.push("Cargo.toml".into());
    files.sort();
    // FNV-1a, 64 bits, over each file's path and contents.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for path in files {
        let bytes = fs::read(&path).expect("a source file is readable");
        for b in path.to_string_lossy().bytes().chain(bytes) {
            hash ^= b as u64;
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    println!("cargo:rustc-env=FIRESWARM_FIRE_SOURCE={hash:016x}");
}
