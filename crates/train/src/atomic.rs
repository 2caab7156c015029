//! Writing files so that a reader (or a resumed run after a crash) sees either the old file or
//! the complete new one, never a half-written file: write a temporary file in the same folder,
//! flush it to disk, then rename it over the target.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Result, RunError};

/// The temporary name `path` is written under before the rename.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path);
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    };
    write().map_err(RunError::io(format!("writing {}", tmp.display())))?;
    rename(&tmp, path)
}

/// Renames a finished temporary file over `path`, then syncs the folder so the rename survives a
/// power cut.
pub fn rename(tmp: &Path, path: &Path) -> Result<()> {
    std::fs::rename(tmp, path).map_err(RunError::io(format!("renaming {} to {}", tmp.display(), path.display())))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // Not every file system lets a folder be opened for syncing; the rename itself is done.
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_whole_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("stylemotion-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.bin");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second, longer").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second, longer");
        assert!(!temp_path(&p).exists());
        let err = write_atomic(&dir.join("missing/b.bin"), b"x").unwrap_err();
        assert!(format!("{err:#}").contains("missing"), "{err:#}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
