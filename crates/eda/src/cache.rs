//! A store of tool results keyed by everything that decides them, under the user's cache
//! directory ([`crate::workdir::cache_dir`]): Verilator's compiled simulators (`sim`),
//! Yosys's mapped netlists with their statistics (`synth`) and decided equivalence proofs
//! (`equiv`, from `gates`). A run that would repeat an identical build, synthesis or proof
//! copies the result instead.
//!
//! An entry is a directory named by its key. It is filled under a temporary name and
//! renamed into place, so a reader sees a whole entry or none; another process evicting
//! an entry under a reader only makes that reader do the work itself. Failing to fill
//! the store fails nothing: it is an optimization.

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// FNV-1a, 128 bits: a stable hash without a dependency; the key is not a security
/// boundary, and 128 bits make an accidental collision between two results implausible.
pub(crate) struct Fnv128(pub(crate) u128);

impl Fnv128 {
    pub(crate) fn new() -> Self {
        Fnv128(0x6c62272e07bb014262b821756295c58d)
    }
    pub(crate) fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= x as u128;
            self.0 = self.0.wrapping_mul(0x0000000001000000000000000000013b);
        }
    }
    /// A length-prefixed field, so that field boundaries cannot shift.
    pub(crate) fn field(&mut self, b: &[u8]) {
        self.bytes(&(b.len() as u64).to_le_bytes());
        self.bytes(b);
    }
    pub(crate) fn key(&self) -> String {
        format!("{:032x}", self.0)
    }
}

/// One kind of cached result: a directory of entries, the least recently used dropped
/// beyond `keep`.
pub(crate) struct Store {
    root: PathBuf,
    keep: usize,
}

impl Store {
    /// The store `name` under the cache directory, created; `None` if it cannot be, or
    /// if `BUMPMUX_NO_CACHE` is set (every result then comes from the tool itself).
    pub(crate) fn open(name: &str, keep: usize) -> Option<Store> {
        if std::env::var_os("BUMPMUX_NO_CACHE").is_some_and(|v| !v.is_empty() && v != "0") {
            return None;
        }
        let root = crate::workdir::cache_dir().join(name);
        std::fs::create_dir_all(&root).ok()?;
        Some(Store { root, keep })
    }

    /// The entry for `key`, marked as just used, if the store holds it.
    pub(crate) fn get(&self, key: &str) -> Option<PathBuf> {
        let entry = self.root.join(key);
        if !entry.is_dir() {
            return None;
        }
        touch(&entry);
        Some(entry)
    }

    /// Store an entry for `key`: `fill` writes its files into a fresh directory, which then
    /// takes the key's name (an entry already there, from a concurrent run, is kept).
    pub(crate) fn put(
        &self,
        key: &str,
        fill: impl FnOnce(&Path) -> std::io::Result<()>,
    ) -> std::io::Result<()> {
        static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let seq = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = self
            .root
            .join(format!(".tmp-{key}-{}-{seq}", std::process::id()));
        let result = (|| {
            std::fs::create_dir_all(&tmp)?;
            fill(&tmp)?;
            touch(&tmp);
            std::fs::rename(&tmp, self.root.join(key))
        })();
        if result.is_err() {
            let _ = std::fs::remove_dir_all(&tmp);
        }
        evict(&self.root, self.keep);
        result
    }
}

/// Copy `from` to `to` through a temporary name beside `to`: a reader of `to` never sees
/// a partial file.
pub(crate) fn copy_into_place(from: &Path, to: &Path) -> std::io::Result<()> {
    let name = to.file_name().unwrap_or_default().to_string_lossy();
    let tmp = to.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::copy(from, &tmp)?;
    std::fs::rename(&tmp, to).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Mark an entry as just used (eviction drops the least recently used).
fn touch(entry: &Path) {
    let _ = std::fs::write(entry.join("last-used"), b"");
}

fn last_used(entry: &Path) -> SystemTime {
    std::fs::metadata(entry.join("last-used"))
        .or_else(|_| std::fs::metadata(entry))
        .and_then(|m| m.modified())
        .unwrap_or(SystemTime::UNIX_EPOCH)
}

/// Keep the `keep` most recently used entries; also drop temporary directories left by
/// runs that died a day ago or more.
fn evict(root: &Path, keep: usize) {
    let Ok(rd) = std::fs::read_dir(root) else {
        return;
    };
    let mut entries = Vec::new();
    for e in rd.flatten() {
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(".tmp-") {
            let age = std::fs::metadata(&path)
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .unwrap_or_default();
            if age > Duration::from_secs(24 * 3600) {
                let _ = std::fs::remove_dir_all(&path);
            }
        } else if path.is_dir() {
            entries.push((last_used(&path), path));
        }
    }
    entries.sort_by_key(|e| std::cmp::Reverse(e.0));
    for (_, path) in entries.into_iter().skip(keep) {
        let _ = std::fs::remove_dir_all(path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eviction_keeps_the_most_recently_used_entries() {
        let root = tempfile::tempdir().unwrap();
        for k in 0..5 {
            let e = root.path().join(format!("{k:032x}"));
            std::fs::create_dir_all(&e).unwrap();
            touch(&e);
            // Distinct, increasing use times.
            let t = SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000 + k);
            std::fs::File::options()
                .write(true)
                .open(e.join("last-used"))
                .unwrap()
                .set_modified(t)
                .unwrap();
        }
        evict(root.path(), 2);
        let mut left: Vec<String> = std::fs::read_dir(root.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, vec![format!("{:032x}", 3), format!("{:032x}", 4)]);
    }

    #[test]
    fn a_put_entry_is_got_whole_and_a_failed_fill_leaves_nothing() {
        let root = tempfile::tempdir().unwrap();
        let s = Store {
            root: root.path().to_path_buf(),
            keep: 8,
        };
        assert!(s.get("k1").is_none());
        s.put("k1", |d| std::fs::write(d.join("a"), b"one"))
            .unwrap();
        let e = s.get("k1").unwrap();
        assert_eq!(std::fs::read(e.join("a")).unwrap(), b"one");
        let err = s.put("k2", |d| {
            std::fs::write(d.join("a"), b"half")?;
            Err(std::io::ErrorKind::Other.into())
        });
        assert!(err.is_err());
        assert!(s.get("k2").is_none());
        let names: Vec<String> = std::fs::read_dir(root.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["k1".to_string()], "no temporary directory left");
    }

    #[test]
    fn the_fnv_hash_matches_its_reference_values() {
        // FNV-1a 128 of "" and "a" (the published test vectors).
        let mut h = Fnv128::new();
        h.bytes(b"");
        assert_eq!(h.0, 0x6c62272e07bb014262b821756295c58d);
        h.bytes(b"a");
        assert_eq!(h.0, 0xd228cb696f1a8caf78912b704e4a8964);
    }
}
