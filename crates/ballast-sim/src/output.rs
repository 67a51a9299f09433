//! Output directories that are never half-written.
//!
//! [`OutDir::prepare`] creates the directory (and missing parents, remembering which it
//! created) and a staging directory `<out>/.partial-<pid>/` in it — which also proves the
//! directory writable — before any computation. Every file of the command is written into the
//! staging directory; [`OutDir::commit`] renames them into `<out>` (a rename within one
//! directory tree is atomic: a reader sees the old file or the new one, never a truncated one)
//! and removes the staging directory. Dropped without `commit` (a refused or failed command), it
//! removes the staging directory and the directories it created, so the output directory is
//! left as it was.

use crate::SimError;
use std::path::{Path, PathBuf};

/// A prepared output directory; see the module doc.
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    staging: PathBuf,
    created: Vec<PathBuf>,
    committed: bool,
}

fn io(path: &Path, e: std::io::Error) -> SimError {
    SimError::Io {
        path: path.to_path_buf(),
        source: e,
    }
}

impl OutDir {
    /// Creates `dir` (with missing parents) and its staging directory; errors name the path.
    pub fn prepare(dir: &Path) -> Result<OutDir, SimError> {
        let mut missing = Vec::new();
        let mut cur = Some(dir);
        while let Some(d) = cur {
            if d.as_os_str().is_empty() {
                break;
            }
            match std::fs::metadata(d) {
                Ok(md) if md.is_dir() => break,
                Ok(_) => {
                    return Err(io(
                        d,
                        std::io::Error::other("exists and is not a directory (--out)"),
                    ))
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    missing.push(d.to_path_buf());
                    cur = d.parent();
                }
                Err(e) => return Err(io(d, e)),
            }
        }
        let mut out = OutDir {
            dir: dir.to_path_buf(),
            staging: dir.join(format!(".partial-{}", std::process::id())),
            created: Vec::new(),
            committed: false,
        };
        for d in missing.iter().rev() {
            match std::fs::create_dir(d) {
                Ok(()) => out.created.push(d.clone()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && d.is_dir() => {}
                Err(e) => return Err(io(d, e)),
            }
        }
        if out.staging.exists() {
            // left by an earlier process with the same id that was killed
            std::fs::remove_dir_all(&out.staging).map_err(|e| io(&out.staging, e))?;
        }
        std::fs::create_dir(&out.staging).map_err(|e| io(&out.staging, e))?;
        Ok(out)
    }

    /// The final directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The staging directory (write everything here).
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// Where `name` is written before the commit.
    pub fn path(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Writes `bytes` to the staged file `name`.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, SimError> {
        let p = self.path(name);
        std::fs::write(&p, bytes).map_err(|e| io(&p, e))?;
        Ok(p)
    }

    /// Moves every staged file into the directory and removes the staging directory; returns
    /// the final paths (sorted). Nothing is moved if a target name is taken by a directory.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, SimError> {
        let mut names = Vec::new();
        for e in std::fs::read_dir(&self.staging).map_err(|e| io(&self.staging, e))? {
            let e = e.map_err(|e| io(&self.staging, e))?;
            names.push(e.file_name());
        }
        names.sort();
        for n in &names {
            let target = self.dir.join(n);
            if target.is_dir() {
                return Err(io(
                    &target,
                    std::io::Error::other("is a directory; cannot replace it with a file"),
                ));
            }
        }
        let mut out = Vec::new();
        for n in &names {
            let (from, to) = (self.staging.join(n), self.dir.join(n));
            std::fs::rename(&from, &to).map_err(|e| io(&to, e))?;
            out.push(to);
        }
        std::fs::remove_dir(&self.staging).map_err(|e| io(&self.staging, e))?;
        self.committed = true;
        Ok(out)
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let _ = std::fs::remove_dir_all(&self.staging);
        for d in self.created.iter().rev() {
            // only if still empty (never remove what someone else put there)
            let _ = std::fs::remove_dir(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ballast-out-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn dropped_leaves_nothing_and_commit_moves_files() {
        let d = tmp("a");
        let target = d.join("x/y");
        {
            let o = OutDir::prepare(&target).unwrap();
            o.write("f.csv", b"1").unwrap();
        }
        assert!(!d.exists(), "created parents are removed on failure");
        let o = OutDir::prepare(&target).unwrap();
        o.write("f.csv", b"1").unwrap();
        let files = o.commit().unwrap();
        assert_eq!(files, vec![target.join("f.csv")]);
        assert_eq!(std::fs::read_dir(&target).unwrap().count(), 1);
        // an existing directory keeps its content when a later command fails
        {
            let o = OutDir::prepare(&target).unwrap();
            o.write("f.csv", b"2").unwrap();
            o.write("g.csv", b"2").unwrap();
        }
        assert_eq!(std::fs::read(target.join("f.csv")).unwrap(), b"1");
        assert_eq!(std::fs::read_dir(&target).unwrap().count(), 1);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_file_in_the_way_is_named() {
        let d = tmp("b");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("file"), b"").unwrap();
        let e = OutDir::prepare(&d.join("file")).unwrap_err().to_string();
        assert!(e.contains("file") && e.contains("not a directory"), "{e}");
        let e = OutDir::prepare(&d.join("file/sub"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("file"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
