//! Where the tools' files go: writing a unit's RTL into a work directory, and the cache
//! directory that Verilator builds and the built-in cell library are kept under.

use crate::Error;
use rtlgen::verilog::RtlFile;
use std::path::{Path, PathBuf};

/// Write files into `dir` (each through a temporary name), returning their paths in order.
pub fn write_files(files: &[RtlFile], dir: &Path) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(Error::write(dir))?;
    let mut paths = Vec::new();
    for f in files {
        let p = dir.join(format!("{}.v", f.module));
        hwmodel::outfile::write_atomic(&p, f.text.as_bytes()).map_err(Error::write(&p))?;
        paths.push(p);
    }
    Ok(paths)
}

/// Where bumpmux keeps compiled simulators and its cell library: `$BUMPMUX_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/bumpmux`, else `$HOME/.cache/bumpmux`, else under the temp dir.
pub fn cache_dir() -> PathBuf {
    let var = |k: &str| std::env::var_os(k).map(PathBuf::from);
    cache_dir_from(
        var("BUMPMUX_CACHE_DIR"),
        var("XDG_CACHE_HOME"),
        var("HOME"),
        std::env::temp_dir(),
    )
}

fn cache_dir_from(
    explicit: Option<PathBuf>,
    xdg: Option<PathBuf>,
    home: Option<PathBuf>,
    temp: PathBuf,
) -> PathBuf {
    let set = |p: &Option<PathBuf>| p.clone().filter(|p| !p.as_os_str().is_empty());
    if let Some(p) = set(&explicit) {
        // Tools run in other directories: a relative path is made absolute now.
        return std::path::absolute(&p).unwrap_or(p);
    }
    // The XDG spec says to ignore a relative XDG_CACHE_HOME.
    if let Some(p) = set(&xdg).filter(|p| p.is_absolute()) {
        return p.join("bumpmux");
    }
    if let Some(p) = set(&home) {
        return p.join(".cache").join("bumpmux");
    }
    temp.join("bumpmux-cache")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cache_dir_follows_the_documented_order() {
        let p = |s: &str| Some(PathBuf::from(s));
        let tmp = PathBuf::from("/tmp");
        let d = |a, b, c| cache_dir_from(a, b, c, tmp.clone());
        assert_eq!(d(p("/c"), p("/x"), p("/h")), PathBuf::from("/c"));
        assert_eq!(d(None, p("/x"), p("/h")), PathBuf::from("/x/bumpmux"));
        assert_eq!(
            d(p(""), p("rel"), p("/h")),
            PathBuf::from("/h/.cache/bumpmux")
        );
        assert_eq!(d(None, None, None), PathBuf::from("/tmp/bumpmux-cache"));
        assert!(d(p("rel/cache"), None, None).is_absolute());
    }
}
