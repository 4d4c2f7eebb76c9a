//! Every file bumpmux writes goes through here.
//!
//! - It is written to a temporary name beside its target and renamed into place, so an
//!   interrupted run never leaves a half-written file under the real name. Live temporary
//!   files are tracked, and [`remove_temporaries`] (called on Ctrl-C) deletes them.
//! - Each directory keeps a manifest, `.bumpmux-files`, of the files bumpmux wrote there
//!   with the SHA-256 of their contents. An existing file is replaced only if the manifest
//!   lists it with its current contents: a file bumpmux did not write, or one edited since,
//!   is refused unless it is first taken over with [`adopt`] (the CLI's `--force`).

use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The manifest's name in each directory bumpmux writes to.
pub const MANIFEST: &str = ".bumpmux-files";
/// Locked while the manifest is updated, so that several bumpmux processes writing one
/// directory (the shards of a sweep) do not lose each other's entries.
pub const MANIFEST_LOCK_FILE: &str = ".bumpmux-files.lock";

/// Temporary files being written now.
static LIVE: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());
/// Serializes manifest updates between threads.
static MANIFEST_LOCK: Mutex<()> = Mutex::new(());

/// Take over the files at `target`, so bumpmux may replace them (the CLI's `--force`
/// on a command's output paths): each is listed in its directory's manifest with its
/// current contents. A directory is taken over with everything under it; a file with
/// the siblings that share its stem (a report's charts and JSON beside it).
pub fn adopt(target: &Path) -> io::Result<()> {
    let is_ours = |n: &str| n == MANIFEST || n == MANIFEST_LOCK_FILE || n.contains(".tmp");
    if target.is_dir() {
        for e in std::fs::read_dir(target)? {
            let p = e?.path();
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
            if p.is_dir() {
                adopt(&p)?;
            } else if let Some(n) = name.filter(|n| !is_ours(n)) {
                record(target, &n, &hex(&Sha256::digest(std::fs::read(&p)?)))?;
            }
        }
        return Ok(());
    }
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Some(stem) = target.file_stem().map(|s| s.to_string_lossy().into_owned()) else {
        return Ok(());
    };
    if !dir.is_dir() {
        return Ok(());
    }
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        let Some(n) = p.file_name().map(|n| n.to_string_lossy().into_owned()) else {
            continue;
        };
        if p.is_file() && n.starts_with(&stem) && !is_ours(&n) {
            record(dir, &n, &hex(&Sha256::digest(std::fs::read(&p)?)))?;
        }
    }
    Ok(())
}

/// Delete every temporary file still being written; for an interrupt handler.
pub fn remove_temporaries() {
    let live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    for p in live.iter() {
        let _ = std::fs::remove_file(p);
    }
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

fn read_manifest(dir: &Path) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(dir.join(MANIFEST)).unwrap_or_default();
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_once("  "))
        .map(|(h, n)| (n.to_string(), h.to_string()))
        .collect()
}

fn record(dir: &Path, name: &str, digest: &str) -> io::Result<()> {
    let _g = MANIFEST_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join(MANIFEST_LOCK_FILE))?;
    lock.lock()?;
    let mut m = read_manifest(dir);
    if m.get(name).map(String::as_str) == Some(digest) {
        return Ok(());
    }
    m.insert(name.to_string(), digest.to_string());
    let mut text = String::from(
        "# Files bumpmux wrote here (SHA-256, name). bumpmux overwrites only these, and only\n\
         # while their contents are unchanged; anything else needs --force.\n",
    );
    for (n, h) in &m {
        text += &format!("{h}  {n}\n");
    }
    let tmp = dir.join(format!("{MANIFEST}.tmp{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, dir.join(MANIFEST))
}

/// Whether `target` may be replaced: it does not exist, or the manifest lists it with its
/// current contents.
fn check_replace(target: &Path) -> io::Result<()> {
    if !target.exists() {
        return Ok(());
    }
    if target.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!("`{}` is a directory", target.display()),
        ));
    }
    let dir = target.parent().unwrap_or(Path::new("."));
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let listed = read_manifest(dir).get(&name).cloned();
    let current = hex(&Sha256::digest(std::fs::read(target)?));
    match listed {
        Some(h) if h == current => Ok(()),
        Some(_) => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!(
                "`{}` was written by bumpmux but has been edited since; pass --force to overwrite it",
                target.display()
            ),
        )),
        None => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!(
                "`{}` exists and was not written by bumpmux (it is not in {}); pass --force to overwrite it",
                target.display(),
                dir.join(MANIFEST).display()
            ),
        )),
    }
}

/// A file being written; it appears under its name only when [`AtomicFile::commit`] runs.
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    w: Option<BufWriter<File>>,
    hash: Sha256,
}

impl AtomicFile {
    pub fn create(target: &Path) -> io::Result<Self> {
        check_replace(target)?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let temp = target.with_file_name(format!(".{name}.tmp{}", std::process::id()));
        LIVE.lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(temp.clone());
        let f = File::create(&temp).inspect_err(|_| {
            LIVE.lock().unwrap_or_else(|e| e.into_inner()).remove(&temp);
        })?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            temp,
            w: Some(BufWriter::with_capacity(1 << 20, f)),
            hash: Sha256::new(),
        })
    }
    pub fn commit(mut self) -> io::Result<()> {
        let w = self.w.take().expect("writer present until commit");
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_data().ok();
        drop(f);
        // Checked again: another run may have put a file there meanwhile.
        check_replace(&self.target)?;
        std::fs::rename(&self.temp, &self.target)?;
        LIVE.lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&self.temp);
        let dir = self.target.parent().unwrap_or(Path::new("."));
        let name = self
            .target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let digest = hex(&std::mem::take(&mut self.hash).finalize());
        record(dir, &name, &digest)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self
            .w
            .as_mut()
            .expect("writer present until commit")
            .write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.w
            .as_mut()
            .expect("writer present until commit")
            .flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.w.is_some() {
            // Not committed: remove the partial file.
            self.w = None;
            let _ = std::fs::remove_file(&self.temp);
        }
        LIVE.lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&self.temp);
    }
}

/// Write a whole file atomically.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(target)?;
    f.write_all(bytes)?;
    f.commit()
}
