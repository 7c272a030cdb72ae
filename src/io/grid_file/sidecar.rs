//! A grid file's sidecar `FILE.meta.json`: the file's identity (what makes two files rows of
//! the same grid, and the shard: the user's JSON object) and the progress (`rows_done`,
//! `rows_total`, `complete`); reading it back as any input.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::RowFile;

/// `FILE.meta.json`.
pub fn sidecar_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".meta.json");
    PathBuf::from(s)
}

/// `v` through its text and back, so that an identity built in memory compares equal to a
/// sidecar read from disk whatever the float parser does.
pub fn through_text(v: Value) -> Value {
    serde_json::from_str(&v.to_string()).unwrap_or(v)
}

/// The sidecar's fields without the progress (rows done) and, for merging, without the shard.
pub fn comparable(sidecar: &Value, with_shard: bool) -> Value {
    let mut v = sidecar.clone();
    if let Some(m) = v.as_object_mut() {
        m.remove("rows_done");
        m.remove("rows_total");
        m.remove("complete");
        if !with_shard {
            m.remove("shard");
        }
    }
    v
}

/// The sidecar: the identity, the rows done, and `complete` = `verified` and every row done.
/// Only a file read back and checked (every row once) is `verified`: a sidecar written while
/// rows are still being appended never says complete.
pub fn sidecar_value(identity: &Value, done: &[usize], total: usize, verified: bool) -> Value {
    let mut v = identity.clone();
    if let Some(m) = v.as_object_mut() {
        let mut done = done.to_vec();
        done.sort_unstable();
        m.insert("rows_total".into(), json!(total));
        m.insert("complete".into(), json!(verified && done.len() == total));
        m.insert("rows_done".into(), json!(done));
    }
    v
}

/// The largest sidecar read: the identity and up to 10⁵ row indices (`rows_done`) take well
/// under a megabyte.
pub const MAX_SIDECAR_BYTES: u64 = 4 << 20;

/// The sidecar of the grid file `path`, read as any input: a regular file of at most
/// [`MAX_SIDECAR_BYTES`] (a FIFO or a device is refused, never waited on), holding a JSON object.
pub fn read_sidecar<K: RowFile>(path: &Path) -> Result<Value, String> {
    let side = sidecar_path(path);
    let text = crate::preset::read_regular_file(&side, MAX_SIDECAR_BYTES).map_err(|e| {
        format!(
            "{}: cannot read its sidecar {}: {e} (not {} file, or the sidecar was removed)",
            path.display(),
            side.display(),
            K::A_NOUN
        )
    })?;
    serde_json::from_str::<Value>(&text)
        .map_err(|e| e.to_string())
        .and_then(|v| {
            if v.is_object() {
                Ok(v)
            } else {
                Err("not a JSON object".into())
            }
        })
        .map_err(|e| format!("{}: not {} sidecar: {e}", side.display(), K::A_NOUN))
}
