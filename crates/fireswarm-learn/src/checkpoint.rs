//! Checkpoints as safetensors files, written atomically: to a temporary file in the same
//! folder, then renamed, so a kill at any moment leaves either the old file or the new one.

use std::{collections::HashMap, path::Path};

use candle_core::{Device, Tensor};

use crate::{error::LearnError, learner::NamedTensor};

fn bad(path: &Path, reason: impl std::fmt::Display) -> LearnError {
    LearnError::Checkpoint { path: path.to_path_buf(), reason: reason.to_string() }
}

/// Writes `tensors` to `path` (atomically).
pub fn save(path: &Path, tensors: &[NamedTensor]) -> Result<(), LearnError> {
    let mut map = HashMap::with_capacity(tensors.len());
    for t in tensors {
        map.insert(t.name.clone(), Tensor::from_slice(&t.data, t.shape.as_slice(), &Device::Cpu)?);
    }
    let tmp = path.with_extension("safetensors.tmp");
    candle_core::safetensors::save(&map, &tmp).map_err(|e| bad(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| bad(path, e))?;
    Ok(())
}

/// Reads every tensor of a checkpoint, sorted by name; refuses a missing or malformed file
/// and non-f32 tensors.
pub fn load(path: &Path) -> Result<Vec<NamedTensor>, LearnError> {
    if !path.is_file() {
        return Err(bad(path, "no such file"));
    }
    let map = candle_core::safetensors::load(path, &Device::Cpu).map_err(|e| bad(path, e))?;
    let mut out = Vec::with_capacity(map.len());
    for (name, t) in map {
        let data =
            t.flatten_all()?.to_vec1::<f32>().map_err(|e| bad(path, format!("tensor `{name}`: {e}")))?;
        out.push(NamedTensor { name, shape: t.dims().to_vec(), data });
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_clear_errors() {
        let dir = std::env::temp_dir().join(format!("fireswarm-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.safetensors");
        let t = vec![NamedTensor { name: "x".into(), shape: vec![2, 1], data: vec![1.0, -2.5] }];
        save(&path, &t).unwrap();
        assert_eq!(load(&path).unwrap(), t);
        assert!(!path.with_extension("safetensors.tmp").exists());
        let e = load(&dir.join("missing.safetensors")).unwrap_err().to_string();
        assert!(e.contains("missing.safetensors") && e.contains("no such file"), "{e}");
        std::fs::write(dir.join("junk.safetensors"), b"not a checkpoint").unwrap();
        assert!(load(&dir.join("junk.safetensors")).unwrap_err().to_string().contains("junk.safetensors"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
