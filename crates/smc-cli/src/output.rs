//! Output files, written so that an interrupted or failed run never leaves a directory that
//! looks finished.
//!
//! [`StagedDir`] creates a hidden sibling `DIR/../.NAME.partial-<pid>-<n>-<nanos>`, everything
//! is written there, and [`StagedDir::commit`] renames it to `DIR` (moving a previous `smc`
//! output aside to `.NAME.old-<pid>-<n>-<nanos>` first and deleting it afterwards). Dropping an
//! uncommitted [`StagedDir`] deletes the staging directory. A directory is only replaced if it
//! is empty or carries the [`MARKER`] file of a previous run: `smc run … --out .` cannot delete
//! your work.
//!
//! * One writer per target: a lock file `DIR/../.NAME.lock` (created with `create_new`,
//!   holding the pid, removed on drop) is taken by [`StagedDir::create`] and held until commit
//!   or drop; a second `smc` writing the same `DIR` fails with [`OutputError::InUse`]. A lock
//!   whose pid is dead (no `/proc/PID` on Linux) is stale and broken.
//! * `--out` that is a symbolic link is written *through*: the link is resolved and the
//!   directory it points to is replaced; the link itself is kept.
//! * Cleanup: with [`install_signal_cleanup`] (the `smc` binary calls it), SIGINT, SIGTERM and
//!   SIGHUP remove the staging directories, backups and locks of the process before it exits
//!   with 128 + the signal. What a SIGKILL leaves (`.NAME.partial-PID-…`, `.NAME.old-PID-…`) is
//!   removed by the next [`StagedDir::create`] into the same parent once PID is dead (on
//!   systems without `/proc`, once the entry is a day old).

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use serde::Serialize;
use smc_scenario::spec::csv_num;
use smc_sim::Record;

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
    /// Another `smc` process (or another writer in this one) is writing the target.
    #[error("{}: in use by another smc process ({}, lock file {}); wait for it to finish, or delete the lock file if no smc is running", target.display(), pid.map_or_else(|| "pid unknown".to_string(), |p| format!("pid {p}")), lock.display())]
    InUse {
        /// The target directory.
        target: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// The pid written in the lock file, if readable.
        pid: Option<u32>,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A name part no other staging directory, backup or stale lock of any process uses:
/// `<pid>-<counter>-<nanos>`.
fn unique() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!(
        "{}-{}-{nanos}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// Paths this process must remove if it is stopped by a signal: staging directories, backups
/// and lock files.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(p: &Path) {
    if let Ok(mut v) = LIVE.lock() {
        v.push(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut v) = LIVE.lock() {
        v.retain(|x| x != p);
    }
}

/// Removes every registered staging directory, backup and lock file (the signal path).
fn remove_registered() {
    let paths = LIVE.lock().map(|mut v| std::mem::take(&mut *v));
    for p in paths.unwrap_or_default() {
        if p.is_dir() {
            let _ = fs::remove_dir_all(&p);
        } else {
            let _ = fs::remove_file(&p);
        }
    }
}

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove this process's staging
/// directories, backups and lock files, then exit with 128 + the signal number. A sweep's
/// journal is not registered and survives, so `--resume` continues it. No-op off Unix.
pub fn install_signal_cleanup() -> io::Result<()> {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
        std::thread::Builder::new()
            .name("smc-signals".into())
            .spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    remove_registered();
                    std::process::exit(128 + sig);
                }
            })?;
    }
    Ok(())
}

/// Whether process `pid` is alive: `Some` on Linux (from `/proc`), `None` where that cannot be
/// told.
fn pid_alive(pid: u32) -> Option<bool> {
    let proc = Path::new("/proc");
    if cfg!(target_os = "linux") && proc.join("self").exists() {
        Some(proc.join(pid.to_string()).exists())
    } else {
        None
    }
}

/// The pid in a staging or backup name `.NAME.partial-PID-…` / `.NAME.old-PID-…`.
fn owner_pid(file_name: &str) -> Option<u32> {
    if !file_name.starts_with('.') {
        return None;
    }
    let rest = [".partial-", ".old-"]
        .iter()
        .find_map(|m| file_name.rfind(m).map(|i| &file_name[i + m.len()..]))?;
    let (pid, tail) = rest.split_once('-')?;
    if tail.is_empty() {
        return None;
    }
    pid.parse().ok()
}

/// Removes staging directories and backups in `parent` left by dead processes (a SIGKILL, a
/// power cut): those whose owner pid is not alive, or, where liveness cannot be told, that are
/// older than a day. Entries of this process are left alone. Best effort: errors are ignored.
pub fn remove_stale(parent: &Path) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    let me = std::process::id();
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = owner_pid(&name.to_string_lossy()) else {
            continue;
        };
        if pid == me || !e.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        let stale = match pid_alive(pid) {
            Some(alive) => !alive,
            None => e
                .metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age.as_secs() > 24 * 3600),
        };
        if stale {
            let _ = fs::remove_dir_all(e.path());
        }
    }
}

/// The lock file of a target: one writer at a time. Removed on drop.
#[derive(Debug)]
struct DirLock {
    path: PathBuf,
}

impl DirLock {
    fn acquire(target: &Path, parent: &Path, name: &str) -> Result<Self, OutputError> {
        let path = parent.join(format!(".{name}.lock"));
        for attempt in 0..2 {
            match fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    register(&path);
                    let lock = Self { path };
                    writeln!(f, "{}", std::process::id()).map_err(io_err(&lock.path))?;
                    return Ok(lock);
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                    let holder = read_pid(&path);
                    let dead = holder.is_some_and(|p| pid_alive(p) == Some(false));
                    if attempt == 0 && dead && break_stale(&path, holder) {
                        continue;
                    }
                    return Err(OutputError::InUse {
                        target: target.to_path_buf(),
                        lock: path,
                        pid: holder,
                    });
                }
                Err(e) => return Err(io_err(&path)(e)),
            }
        }
        Err(OutputError::InUse {
            target: target.to_path_buf(),
            pid: read_pid(&path),
            lock: path,
        })
    }
}

fn read_pid(path: &Path) -> Option<u32> {
    fs::read_to_string(path).ok()?.trim().parse().ok()
}

/// Removes a stale lock of dead process `dead`. The lock is first renamed to a unique name
/// (only one process wins the rename); if what was renamed is not the dead process's lock (a
/// fresh one replaced it meanwhile) it is put back. True when the stale lock is gone.
fn break_stale(path: &Path, dead: Option<u32>) -> bool {
    let aside = path.with_extension(format!("lock.stale-{}", unique()));
    if fs::rename(path, &aside).is_err() {
        // Someone else broke it: try again to create.
        return true;
    }
    if read_pid(&aside) == dead {
        let _ = fs::remove_file(&aside);
        true
    } else {
        let _ = fs::hard_link(&aside, path);
        let _ = fs::remove_file(&aside);
        false
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
        unregister(&self.path);
    }
}

/// A staging directory that becomes `target` on [`StagedDir::commit`].
#[derive(Debug)]
pub struct StagedDir {
    /// The directory replaced (a symbolic link given as target resolved).
    target: PathBuf,
    /// The target as given.
    shown: PathBuf,
    staging: PathBuf,
    committed: bool,
    /// Held until commit or drop.
    _lock: DirLock,
}

/// `target`, with a symbolic link resolved (write through the link).
fn resolve(target: &Path) -> Result<PathBuf, OutputError> {
    match fs::symlink_metadata(target) {
        Ok(md) if md.file_type().is_symlink() => fs::canonicalize(target).map_err(io_err(target)),
        _ => Ok(target.to_path_buf()),
    }
}

/// Takes the writer's lock of directory `target` in place (`smc sweep` and `smc sweep merge`
/// write into their `--out` directly, journal first, rather than through a [`StagedDir`]):
/// the same lock file a [`StagedDir`] of that target takes, so a second `smc` writing the same
/// directory fails with [`OutputError::InUse`] instead of interleaving its rows with the first
/// one's. Released when the returned guard drops.
pub fn lock_in_place(target: &Path) -> Result<impl Drop, OutputError> {
    let target_resolved = resolve(target)?;
    let parent = match target_resolved.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&parent).map_err(io_err(&parent))?;
    let name = target_resolved
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    DirLock::acquire(target, &parent, &name)
}

impl StagedDir {
    /// Checks that `target` may be (re)placed, takes its lock (or fails with
    /// [`OutputError::InUse`]), removes stale staging directories of dead processes beside it
    /// and creates the staging directory. A `target` that is a symbolic link is resolved: the
    /// directory it points to is the one replaced.
    pub fn create(target: &Path) -> Result<Self, OutputError> {
        let shown = target.to_path_buf();
        let target = resolve(target)?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent).map_err(io_err(&parent))?;
        let name = target
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        let lock = DirLock::acquire(&shown, &parent, &name)?;
        // Under the lock: another writer's commit moves the target away for a moment, so
        // looking at it before holding the lock could see it half-replaced.
        check_replaceable(&target)?;
        remove_stale(&parent);
        let staging = parent.join(format!(".{name}.partial-{}", unique()));
        fs::create_dir(&staging).map_err(io_err(&staging))?;
        register(&staging);
        Ok(Self {
            target,
            shown,
            staging,
            committed: false,
            _lock: lock,
        })
    }

    /// The directory to write into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final directory (a symbolic link given as target resolved).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// A path inside the staging directory.
    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Writes the marker and moves the staging directory to the target; returns the target as
    /// given to [`StagedDir::create`]. On failure the previous output is put back.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        let marker = self.staging.join(MARKER);
        fs::write(
            &marker,
            b"written by smc; this directory may be replaced by the next run\n",
        )
        .map_err(io_err(&marker))?;
        // The target may have appeared meanwhile (a writer that is not smc): check again.
        check_replaceable(&self.target)?;
        let old = if self.target.exists() {
            let name = self
                .target
                .file_name()
                .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
            let old = self
                .staging
                .with_file_name(format!(".{name}.old-{}", unique()));
            register(&old);
            if let Err(e) = fs::rename(&self.target, &old) {
                unregister(&old);
                return Err(io_err(&self.target)(e));
            }
            Some(old)
        } else {
            None
        };
        if let Err(e) = fs::rename(&self.staging, &self.target) {
            if let Some(old) = &old {
                if fs::rename(old, &self.target).is_ok() {
                    unregister(old);
                }
            }
            return Err(io_err(&self.target)(e));
        }
        self.committed = true;
        unregister(&self.staging);
        if let Some(old) = old {
            let r = fs::remove_dir_all(&old);
            unregister(&old);
            r.map_err(io_err(&old))?;
        }
        Ok(self.shown.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
            unregister(&self.staging);
        }
        // The lock is released after this, when the field `_lock` is dropped.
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

/// One run's trajectory for the writers and figures: the simulator's own record (moved, not
/// copied) and the label that names the run in legends.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Label for legends (`paper-asta`, `sta`, …).
    pub label: String,
    /// The record on the output grid.
    pub record: Record,
}

impl Trajectory {
    /// A labelled record.
    pub fn new(label: &str, record: Record) -> Self {
        Self {
            label: label.to_string(),
            record,
        }
    }
    /// n.
    pub fn n(&self) -> usize {
        self.record.state_dim()
    }
    /// m.
    pub fn m(&self) -> usize {
        self.record.input_dim()
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.record.len()
    }
    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.record.is_empty()
    }
    /// The grid times.
    pub fn t(&self) -> &[f64] {
        self.record.times()
    }
    /// Column `i` of z.
    pub fn z_col(&self, i: usize) -> Vec<f64> {
        self.record.z_component(i).collect()
    }
    /// Column `i` of u.
    pub fn u_col(&self, i: usize) -> Vec<f64> {
        self.record.u_component(i).collect()
    }
    /// Column `i` of s.
    pub fn s_col(&self, i: usize) -> Vec<f64> {
        (0..self.len()).map(|k| self.record.s(k)[i]).collect()
    }
    /// The memory column labelled `label`, if any.
    pub fn w_col(&self, label: &str) -> Option<Vec<f64>> {
        let i = self.record.memory_index(label)?;
        Some(self.record.w_component(i).collect())
    }
    /// The CSV header: t, z1…zn, u1…um, s1…sm, memory labels.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["t".to_string()];
        h.extend((1..=self.n()).map(|i| format!("z{i}")));
        h.extend((1..=self.m()).map(|i| format!("u{i}")));
        h.extend((1..=self.m()).map(|i| format!("s{i}")));
        h.extend((0..self.record.memory_dim()).map(|i| self.record.memory_name(i)));
        h
    }
}

/// Writes `trajectory.csv`: the header, then one row per output-grid time. Numbers use Rust's
/// shortest round-trip formatting (parsing them back gives the same `f64`).
pub fn write_csv(path: &Path, run: &Trajectory) -> Result<(), OutputError> {
    let f = fs::File::create(path).map_err(io_err(path))?;
    let mut w = io::BufWriter::new(f);
    let rec = &run.record;
    let mut line = run.header().join(",");
    line.push('\n');
    w.write_all(line.as_bytes()).map_err(io_err(path))?;
    for k in 0..run.len() {
        line.clear();
        line.push_str(&csv_num(rec.t(k)));
        let rows: [&[f64]; 4] = [rec.z(k), rec.u(k), rec.s(k), rec.w(k)];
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

    /// Hidden entries `.out.*` beside `out` in `base`.
    fn hidden(base: &Path) -> Vec<String> {
        fs::read_dir(base)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".out."))
            .collect()
    }

    /// Issue 17.2: every writer used the backup name `.NAME.old`; after one collision the
    /// backup stayed and every later commit into that target failed. Now each commit either
    /// succeeds or is refused as "in use", the target is always one complete output and no
    /// hidden `.out.*` entry is left.
    #[test]
    fn racing_commits_into_one_target_succeed_or_are_in_use_and_leave_nothing() {
        let base = tmp("race");
        let target = base.join("out");
        let (mut ok, mut busy) = (0, 0);
        for round in 0..20 {
            let results: Vec<Result<PathBuf, OutputError>> = std::thread::scope(|s| {
                let hs: Vec<_> = (0..4)
                    .map(|t| {
                        let target = &target;
                        s.spawn(move || {
                            let st = StagedDir::create(target)?;
                            let tag = format!("{round}-{t}");
                            fs::write(st.file("a.txt"), &tag).unwrap();
                            fs::write(st.file("b.txt"), &tag).unwrap();
                            st.commit()
                        })
                    })
                    .collect();
                hs.into_iter().map(|h| h.join().unwrap()).collect()
            });
            for r in results {
                match r {
                    Ok(_) => ok += 1,
                    Err(e @ OutputError::InUse { .. }) => {
                        assert!(e.to_string().contains("in use"), "{e}");
                        busy += 1;
                    }
                    Err(e) => panic!("round {round}: {e}"),
                }
            }
            let a = fs::read_to_string(target.join("a.txt")).unwrap();
            assert_eq!(fs::read_to_string(target.join("b.txt")).unwrap(), a);
            assert!(target.join(MARKER).exists());
            assert!(hidden(&base).is_empty(), "{:?}", hidden(&base));
        }
        assert!(ok >= 20, "{ok} commits, {busy} in use");
        let _ = fs::remove_dir_all(base);
    }

    #[test]
    fn lock_of_a_dead_process_is_broken_and_a_live_one_is_in_use() {
        let base = tmp("lock");
        fs::create_dir_all(&base).unwrap();
        let target = base.join("out");
        let lock = base.join(".out.lock");
        // A live holder (this process).
        fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
        let e = StagedDir::create(&target).unwrap_err();
        assert!(matches!(e, OutputError::InUse { .. }), "{e}");
        assert!(e.to_string().contains(".out.lock"), "{e}");
        if pid_alive(1) == Some(true) {
            // A dead holder: a reaped child.
            let mut c = std::process::Command::new("true").spawn().unwrap();
            let dead = c.id();
            c.wait().unwrap();
            fs::write(&lock, format!("{dead}\n")).unwrap();
            let st = StagedDir::create(&target).unwrap();
            st.commit().unwrap();
            assert!(!lock.exists());
        }
        let _ = fs::remove_dir_all(base);
    }

    /// Issue 17.10: a SIGKILL leaves `.NAME.partial-PID-…`; the next run into the same parent
    /// removes it once PID is dead (and leaves live processes' and foreign entries alone).
    #[test]
    fn stale_staging_dirs_of_dead_processes_are_removed_by_the_next_run() {
        if pid_alive(1) != Some(true) {
            return;
        }
        let base = tmp("stale");
        fs::create_dir_all(&base).unwrap();
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let dead = c.id();
        c.wait().unwrap();
        let stale = base.join(format!(".other.partial-{dead}-0-1"));
        let stale_old = base.join(format!(".out.old-{dead}-3-4"));
        let live = base.join(".other.partial-1-0-1");
        let mine = base.join(".notes.partial-x");
        for d in [&stale, &stale_old, &live, &mine] {
            fs::create_dir_all(d.join("sub")).unwrap();
        }
        StagedDir::create(&base.join("out"))
            .unwrap()
            .commit()
            .unwrap();
        assert!(!stale.exists() && !stale_old.exists());
        assert!(live.exists() && mine.exists());
        let _ = fs::remove_dir_all(base);
    }

    /// Issue 17.5: `--out` that is a symbolic link was replaced by a directory (the link was
    /// lost). The rule: write through the link.
    #[cfg(unix)]
    #[test]
    fn symlinked_target_is_written_through_and_the_link_kept() {
        let base = tmp("link");
        let real = base.join("real");
        fs::create_dir_all(&real).unwrap();
        let link = base.join("out");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        for tag in ["1", "2"] {
            let st = StagedDir::create(&link).unwrap();
            fs::write(st.file("a.txt"), tag).unwrap();
            assert_eq!(st.commit().unwrap(), link);
            assert!(fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            assert_eq!(fs::read_to_string(real.join("a.txt")).unwrap(), tag);
        }
        let _ = fs::remove_dir_all(base);
    }

    #[test]
    fn owner_pid_reads_staging_and_backup_names_only() {
        assert_eq!(owner_pid(".out.partial-12-3-4"), Some(12));
        assert_eq!(owner_pid(".a.b.old-7-0-1"), Some(7));
        assert_eq!(owner_pid("out.partial-12-3-4"), None);
        assert_eq!(owner_pid(".out.partial-12"), None);
        assert_eq!(owner_pid(".out.lock"), None);
    }

    #[test]
    fn csv_roundtrips_numbers() {
        let base = tmp("csv");
        fs::create_dir_all(&base).unwrap();
        let labels = vec![
            smc_core::StateLabel {
                name: "sigma",
                index: Some(1),
            },
            smc_core::StateLabel {
                name: "kappa_hat",
                index: None,
            },
        ];
        let mut rec = Record::with_capacity(2, 2, 1, 2, labels);
        rec.push(0.0, &[1.0, -5.0], &[3.5], &[0.25], &[0.0, 1.0]);
        rec.push(
            0.1,
            &[0.1 + 0.2, 1e-300],
            &[-2.0],
            &[f64::MIN_POSITIVE],
            &[-0.5, 1.125],
        );
        let run = Trajectory::new("x", rec);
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
