//! Output files, written so that an interrupted or failed run never leaves a directory that
//! looks finished.
//!
//! [`StagedDir`] creates a hidden sibling `DIR/../.NAME.partial-<pid>-<nanos>`, everything is
//! written there, and [`StagedDir::commit`] renames it to `DIR` (moving a previous `smc` output
//! aside first and deleting it afterwards). Dropping an uncommitted [`StagedDir`] deletes the
//! staging directory. A crash (SIGKILL) can leave a `.partial-` directory behind, never a `DIR`.
//! A directory is only replaced if it is empty or carries the [`MARKER`] file of a previous
//! run: `smc run … --out .` cannot delete your work.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;
use smc_scenario::spec::csv_num;

/// Name of the marker file that identifies a directory written by `smc`.
pub const MARKER: &str = ".smc-output";

/// Errors of the output stage.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An I/O operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: io::Error,
    },
    /// The target exists and is not an `smc` output directory.
    #[error("{}: exists, is not empty and was not written by smc (no {MARKER} file); refusing to replace it", .0.display())]
    Foreign(PathBuf),
    /// The target exists and is not a directory.
    #[error("{}: exists and is not a directory", .0.display())]
    NotADirectory(PathBuf),
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A staging directory that becomes `target` on [`StagedDir::commit`].
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Checks that `target` may be (re)placed and creates the staging directory beside it.
    pub fn create(target: &Path) -> Result<Self, OutputError> {
        check_replaceable(target)?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent).map_err(io_err(&parent))?;
        let name = target
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let staging = parent.join(format!(".{name}.partial-{}-{nanos}", std::process::id()));
        fs::create_dir(&staging).map_err(io_err(&staging))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// The directory to write into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final directory.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// A path inside the staging directory.
    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Writes the marker and moves the staging directory to the target.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        let marker = self.staging.join(MARKER);
        fs::write(
            &marker,
            b"written by smc; this directory may be replaced by the next run\n",
        )
        .map_err(io_err(&marker))?;
        // The target may have appeared meanwhile: check again.
        check_replaceable(&self.target)?;
        let old = if self.target.exists() {
            let old = self.staging.with_extension("old");
            fs::rename(&self.target, &old).map_err(io_err(&self.target))?;
            Some(old)
        } else {
            None
        };
        fs::rename(&self.staging, &self.target).map_err(io_err(&self.target))?;
        self.committed = true;
        if let Some(old) = old {
            fs::remove_dir_all(&old).map_err(io_err(&old))?;
        }
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

fn check_replaceable(target: &Path) -> Result<(), OutputError> {
    match fs::metadata(target) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(OutputError::Io {
            path: target.to_path_buf(),
            source,
        }),
        Ok(md) if !md.is_dir() => Err(OutputError::NotADirectory(target.to_path_buf())),
        Ok(_) => {
            if target.join(MARKER).exists() {
                return Ok(());
            }
            let mut it = fs::read_dir(target).map_err(io_err(target))?;
            if it.next().is_none() {
                Ok(())
            } else {
                Err(OutputError::Foreign(target.to_path_buf()))
            }
        }
    }
}

/// One run's trajectory on the output grid, flattened row by row (a copy of the simulator's
/// record, in a form the writers and figures need).
#[derive(Clone, Debug, Default)]
pub struct RunData {
    /// Label for legends (`paper-asta`, `sta`, …).
    pub label: String,
    /// n.
    pub n: usize,
    /// m.
    pub m: usize,
    /// Memory labels (`sigma1`, …, `kappa_hat`).
    pub memory_labels: Vec<String>,
    /// Times.
    pub t: Vec<f64>,
    /// z rows (len·n).
    pub z: Vec<f64>,
    /// u rows (len·m).
    pub u: Vec<f64>,
    /// s rows (len·m).
    pub s: Vec<f64>,
    /// w rows (len·q).
    pub w: Vec<f64>,
}

impl RunData {
    /// q, the number of memory components.
    pub fn q(&self) -> usize {
        self.memory_labels.len()
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Column `i` of z.
    pub fn z_col(&self, i: usize) -> Vec<f64> {
        col(&self.z, self.n, i)
    }
    /// Column `i` of u.
    pub fn u_col(&self, i: usize) -> Vec<f64> {
        col(&self.u, self.m, i)
    }
    /// Column `i` of s.
    pub fn s_col(&self, i: usize) -> Vec<f64> {
        col(&self.s, self.m, i)
    }
    /// The memory column labelled `label`, if any.
    pub fn w_col(&self, label: &str) -> Option<Vec<f64>> {
        let i = self.memory_labels.iter().position(|l| l == label)?;
        Some(col(&self.w, self.q(), i))
    }
    /// The CSV header: t, z1…zn, u1…um, s1…sm, memory labels.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["t".to_string()];
        h.extend((1..=self.n).map(|i| format!("z{i}")));
        h.extend((1..=self.m).map(|i| format!("u{i}")));
        h.extend((1..=self.m).map(|i| format!("s{i}")));
        h.extend(self.memory_labels.iter().cloned());
        h
    }
}

fn col(data: &[f64], stride: usize, i: usize) -> Vec<f64> {
    if stride == 0 {
        return Vec::new();
    }
    data.chunks_exact(stride).map(|r| r[i]).collect()
}

/// Writes `trajectory.csv`: the header, then one row per output-grid time. Numbers use Rust's
/// shortest round-trip formatting (parsing them back gives the same `f64`).
pub fn write_csv(path: &Path, run: &RunData) -> Result<(), OutputError> {
    let f = fs::File::create(path).map_err(io_err(path))?;
    let mut w = io::BufWriter::new(f);
    let q = run.q();
    let mut line = run.header().join(",");
    line.push('\n');
    w.write_all(line.as_bytes()).map_err(io_err(path))?;
    for k in 0..run.len() {
        line.clear();
        line.push_str(&csv_num(run.t[k]));
        let rows: [&[f64]; 4] = [
            &run.z[k * run.n..(k + 1) * run.n],
            &run.u[k * run.m..(k + 1) * run.m],
            &run.s[k * run.m..(k + 1) * run.m],
            &run.w[k * q..(k + 1) * q],
        ];
        for x in rows.iter().flat_map(|r| r.iter()) {
            line.push(',');
            line.push_str(&csv_num(*x));
        }
        line.push('\n');
        w.write_all(line.as_bytes()).map_err(io_err(path))?;
    }
    w.flush().map_err(io_err(path))
}

/// Writes any serialisable value as pretty JSON (non-finite floats become `null`).
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| OutputError::Io {
        path: path.to_path_buf(),
        source: io::Error::other(e),
    })?;
    fs::write(path, text + "\n").map_err(io_err(path))
}

/// Writes a text file.
pub fn write_text(path: &Path, text: &str) -> Result<(), OutputError> {
    fs::write(path, text).map_err(io_err(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("smc-cli-out-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn dropped_stage_leaves_nothing() {
        let target = tmp("drop").join("out");
        {
            let st = StagedDir::create(&target).unwrap();
            fs::write(st.file("metrics.json"), "{}").unwrap();
            assert!(st.path().exists());
        }
        assert!(!target.exists());
        let leftovers: Vec<_> = fs::read_dir(target.parent().unwrap()).unwrap().collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }

    #[test]
    fn commit_replaces_previous_output_but_not_foreign_dirs() {
        let base = tmp("commit");
        let target = base.join("out");
        let st = StagedDir::create(&target).unwrap();
        fs::write(st.file("a.txt"), "1").unwrap();
        st.commit().unwrap();
        assert_eq!(fs::read_to_string(target.join("a.txt")).unwrap(), "1");
        let st = StagedDir::create(&target).unwrap();
        fs::write(st.file("b.txt"), "2").unwrap();
        st.commit().unwrap();
        assert!(!target.join("a.txt").exists());
        assert!(target.join("b.txt").exists());

        let foreign = base.join("mine");
        fs::create_dir_all(&foreign).unwrap();
        fs::write(foreign.join("thesis.tex"), "x").unwrap();
        assert!(matches!(
            StagedDir::create(&foreign),
            Err(OutputError::Foreign(_))
        ));
        assert!(foreign.join("thesis.tex").exists());
    }

    #[test]
    fn csv_roundtrips_numbers() {
        let base = tmp("csv");
        fs::create_dir_all(&base).unwrap();
        let run = RunData {
            label: "x".into(),
            n: 2,
            m: 1,
            memory_labels: vec!["sigma1".into(), "kappa_hat".into()],
            t: vec![0.0, 0.1],
            z: vec![1.0, -5.0, 0.1 + 0.2, 1e-300],
            u: vec![3.5, -2.0],
            s: vec![0.25, f64::MIN_POSITIVE],
            w: vec![0.0, 1.0, -0.5, 1.125],
        };
        let p = base.join("t.csv");
        write_csv(&p, &run).unwrap();
        let text = fs::read_to_string(&p).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), "t,z1,z2,u1,s1,sigma1,kappa_hat");
        let row: Vec<f64> = lines
            .nth(1)
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(
            row,
            vec![0.1, 0.1 + 0.2, 1e-300, -2.0, f64::MIN_POSITIVE, -0.5, 1.125]
        );
    }
}
