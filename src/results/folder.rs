//! The output folder of a sweep: which folders railsweep may write, the lock that keeps
//! two runs out of one folder, the partial result an interrupted run leaves, and the
//! atomic publication of a finished one.
//!
//! For an output folder `P/NAME` railsweep works in `P/.NAME.partial/`:
//!
//! * `lock` — an advisory lock (`flock`) held for the whole run, with the holder's PID;
//!   a second run into the same folder is refused at once, naming that PID;
//! * `result/` — the result being written: `variants.csv` grows batch by batch and
//!   `manifest.json` says `"complete": false` and how many batches are in it after
//!   each one (a checkpoint), `"complete": true` at the end.
//!
//! A finished result is published by swapping `result/` with `P/NAME` in one
//! `renameat2(RENAME_EXCHANGE)` (or by moving it in where `P/NAME` does not exist): the
//! new result appears complete or not at all, and the old one is never half-deleted in
//! place (it is removed from `result/`, where it landed, after the swap). The work
//! folder is removed after a successful run; after an interrupted one it stays, and
//! `railsweep run SWEEP --resume` continues it.
//!
//! railsweep never deletes what it did not write: `P/NAME` is used only when it is new,
//! empty, or holds a railsweep result (recognised by its manifest, every entry listed
//! in it) of the same sweep file (or of another sweep, with `--force`); the file system
//! root, the home folder, the working folder and its parents, a folder holding the
//! sweep file, and `results/` itself are always refused.

use super::manifest::{Manifest, ReadError};
use crate::error::UsageError;
use serde_json::Value;
use std::fs::File;
use std::path::{Component, Path, PathBuf};

/// Name of the work folder's lock file.
const LOCK: &str = "lock";
/// Name of the result being written, inside the work folder.
const RESULT: &str = "result";
/// Where the old result goes when the atomic swap is not available.
const OLD: &str = "old";
/// Longest output folder name (leaves room for `.NAME.partial` within NAME_MAX).
const MAX_NAME: usize = 200;

/// A resolved output folder.
#[derive(Clone, Debug)]
pub struct OutDir {
    /// The folder as the user named it (for messages).
    pub given: PathBuf,
    /// Absolute, normalised, symbolic links of existing parts resolved.
    pub path: PathBuf,
    /// Its parent folder.
    pub parent: PathBuf,
    /// Its last component.
    pub name: String,
    /// The work folder `parent/.name.partial`.
    pub work: PathBuf,
}

/// What an output folder holds now.
#[derive(Clone, Debug, PartialEq)]
pub enum Occupant {
    /// It does not exist.
    Absent,
    /// An empty folder.
    Empty,
    /// A railsweep result.
    Result(ResultInfo),
}

/// What a railsweep result's manifest says about it.
#[derive(Clone, Debug, PartialEq)]
pub struct ResultInfo {
    /// The sweep's name.
    pub name: String,
    /// The sweep file it came from, as recorded.
    pub sweep_file: String,
    /// Whether that is the sweep file of this run.
    pub same_sweep: bool,
    /// The run's fingerprint ([`super::manifest::fingerprint`]), if recorded.
    pub fingerprint: Option<String>,
    /// `"complete"` in the manifest (results of older versions: true).
    pub complete: bool,
    /// The manifest itself, untyped: it may be any railsweep version's (see
    /// [`Manifest`] for the typed form of the manifests railsweep writes now).
    pub manifest: Value,
}

/// Lexically normalised absolute form of `p` (`.` and `..` resolved, no file system access).
fn absolute(p: &Path) -> std::io::Result<PathBuf> {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()?.join(p)
    };
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other.as_os_str()),
        }
    }
    Ok(out)
}

/// `p` with its longest existing prefix canonicalised (symbolic links resolved).
fn resolve(p: &Path) -> PathBuf {
    if let Ok(c) = p.canonicalize() {
        return c;
    }
    match (p.parent(), p.file_name()) {
        (Some(parent), Some(name)) => resolve(parent).join(name),
        _ => p.to_path_buf(),
    }
}

fn refuse(out: &Path, what: &str, fix: &str) -> UsageError {
    UsageError(format!(
        "--out {}: {what}; railsweep never writes into it (it would replace what is there); {fix}",
        out.display()
    ))
}

/// The canonical form of the sweep file (to recognise results of the same sweep).
pub fn sweep_identity(sweep_file: &Path) -> PathBuf {
    sweep_file
        .canonicalize()
        .unwrap_or_else(|_| resolve(&absolute(sweep_file).unwrap_or_default()))
}

impl OutDir {
    /// Resolves `out` and applies the rules that do not depend on its content: the root,
    /// the home folder, the working folder and its parents, a folder holding the sweep
    /// file and `results/` itself are refused.
    pub fn resolve(out: &Path, sweep_file: &Path) -> Result<OutDir, UsageError> {
        let fix = "give a new folder, e.g. --out results/my-run";
        let abs = absolute(out).map_err(|e| UsageError(format!("--out {}: {e}", out.display())))?;
        let path = resolve(&abs);
        let cwd = std::env::current_dir()
            .map(|c| resolve(&c))
            .unwrap_or_default();
        let (Some(parent), Some(name)) = (path.parent(), path.file_name()) else {
            return Err(refuse(out, "that is the file system root", fix));
        };
        if let Some(home) = std::env::var_os("HOME")
            .map(PathBuf::from)
            .map(|h| resolve(&h))
        {
            if path == home {
                return Err(refuse(out, "that is your home folder", fix));
            }
        }
        if cwd.starts_with(&path) {
            return Err(refuse(
                out,
                "that is the working folder or one of its parents",
                fix,
            ));
        }
        if sweep_identity(sweep_file).starts_with(&path) {
            return Err(refuse(out, "that folder holds the sweep file", fix));
        }
        if path == cwd.join("results") {
            return Err(refuse(
                out,
                "that is the results folder itself, where every sweep has its own folder results/NAME",
                "leave --out out (the sweep goes to results/NAME) or give results/SOMETHING",
            ));
        }
        let name = name.to_string_lossy().into_owned();
        if name.len() > MAX_NAME {
            return Err(UsageError(format!(
                "--out {}: the folder name has {} bytes, more than {MAX_NAME}; give a shorter name",
                out.display(),
                name.len()
            )));
        }
        let parent = parent.to_path_buf();
        let work = parent.join(format!(".{name}.partial"));
        Ok(OutDir {
            given: out.to_path_buf(),
            path,
            parent,
            name,
            work,
        })
    }

    /// The result being written (inside the work folder).
    pub fn staging(&self) -> PathBuf {
        self.work.join(RESULT)
    }

    /// What the output folder holds. A folder with anything railsweep did not write in
    /// it, or that is not a folder, is refused; so is another sweep's result unless
    /// `force`.
    pub fn occupant(&self, sweep: &Path, force: bool) -> Result<Occupant, UsageError> {
        let info = match inspect_result(&self.path, sweep) {
            Ok(o) => o,
            Err(what) => {
                return Err(refuse(
                    &self.given,
                    &what,
                    "give a new or empty folder, e.g. --out results/my-run",
                ))
            }
        };
        if let Occupant::Result(r) = &info {
            if !r.same_sweep && !force {
                return Err(UsageError(format!(
                    "--out {}: it holds the result of another sweep (`{}` from {}); choose another folder with --out, give this sweep another `name`, or pass --force to replace that result",
                    self.given.display(),
                    r.name,
                    r.sweep_file
                )));
            }
        }
        Ok(info)
    }

    /// Takes the folder's lock (creating the work folder); refused when another
    /// railsweep process holds it.
    pub fn lock(&self) -> Result<Lock, UsageError> {
        Lock::acquire(&self.work).map_err(|e| match e {
            LockError::Busy(pid) => UsageError(format!(
                "--out {}: another railsweep run (PID {pid}) is writing into this folder now (lock {}); wait for it to finish, or choose another folder with --out",
                self.given.display(),
                self.work.join(LOCK).display()
            )),
            LockError::Io(e) => UsageError(format!(
                "--out {}: cannot create the work folder {}: {e}",
                self.given.display(),
                self.work.display()
            )),
        })
    }

    /// Swaps the finished result in `staging()` with the output folder, atomically
    /// where the file system allows, then removes what railsweep left in the work
    /// folder. The caller holds `lock`, which this releases.
    pub fn publish(&self, lock: Lock, sweep: &Path) -> anyhow::Result<()> {
        use anyhow::Context;
        let staging = self.staging();
        // The folder may have changed during the run: check again that nothing but a
        // railsweep result (of any sweep: the run was allowed to replace it) is there.
        if let Err(what) = inspect_result(&self.path, sweep) {
            anyhow::bail!(
                "{} changed during the run: {what}; the finished result stays in {} (move it yourself)",
                self.given.display(),
                staging.display()
            );
        }
        if self.path.exists() {
            match exchange(&staging, &self.path) {
                Ok(()) => {
                    // `staging` now holds the previous result (or the empty folder).
                    std::fs::remove_dir_all(&staging).with_context(|| {
                        format!(
                            "removing the previous result (now in {})",
                            staging.display()
                        )
                    })?;
                }
                Err(_) => {
                    // No atomic swap here (file system or OS): move the old result
                    // aside first. A crash between the two renames leaves both complete,
                    // the old one in the work folder, which the next run reports.
                    let old = self.work.join(OLD);
                    std::fs::rename(&self.path, &old)
                        .with_context(|| format!("moving {} aside", self.path.display()))?;
                    std::fs::rename(&staging, &self.path).with_context(|| {
                        format!("moving the result into {}", self.path.display())
                    })?;
                    std::fs::remove_dir_all(&old).with_context(|| {
                        format!("removing the previous result {}", old.display())
                    })?;
                }
            }
        } else {
            std::fs::rename(&staging, &self.path)
                .with_context(|| format!("moving the result into {}", self.path.display()))?;
        }
        sync_dir(&self.parent);
        lock.release_and_remove();
        Ok(())
    }
}

/// Reads the output folder: `Err(what is wrong)` for anything but nothing, an empty
/// folder, or a railsweep result whose every entry its manifest lists.
fn inspect_result(path: &Path, sweep: &Path) -> Result<Occupant, String> {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Occupant::Absent),
        Err(e) => return Err(format!("cannot read it: {e}")),
    };
    if !meta.is_dir() {
        return Err("it exists and is not a folder".into());
    }
    let mut entries: Vec<String> = std::fs::read_dir(path)
        .map_err(|e| format!("cannot list it: {e}"))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    entries.sort();
    if entries.is_empty() {
        return Ok(Occupant::Empty);
    }
    let listing = |names: &[String]| {
        let shown: Vec<&str> = names.iter().take(5).map(|s| s.as_str()).collect();
        let more = names.len().saturating_sub(5);
        if more > 0 {
            format!("{} and {more} more", shown.join(", "))
        } else {
            shown.join(", ")
        }
    };
    // Untyped on purpose: a result of any railsweep version is recognised, and the
    // oldest ones lack much of what [`Manifest`] holds (units, `complete`,
    // `fingerprint`, `sweep_file_canonical`; `sweep_file` was top-level). A foreign or
    // unreadable manifest is no result (refused by the callers, exit 2).
    let manifest = std::fs::read_to_string(path.join(super::manifest::FILE))
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .filter(|m| m.get("railsweep").is_some() && m.get("files").is_some_and(Value::is_object));
    let Some(m) = manifest else {
        let results: Vec<String> = entries
            .iter()
            .filter(|e| path.join(e).join(super::manifest::FILE).is_file())
            .cloned()
            .collect();
        if !results.is_empty() {
            return Err(format!(
                "it holds other sweeps' results ({}), not a result of its own",
                listing(&results)
            ));
        }
        return Err(format!(
            "it is not empty and holds no railsweep result ({})",
            listing(&entries)
        ));
    };
    let files = m["files"].as_object().expect("checked above");
    let mut foreign: Vec<String> = entries
        .iter()
        .filter(|e| e.as_str() != super::manifest::FILE && !files.contains_key(e.as_str()))
        .cloned()
        .collect();
    // The array folder: railsweep wrote one `.npy` per column it lists, and axes.json.
    let npy = path.join(super::npy::FOLDER);
    if files.contains_key(super::npy::FOLDER) && npy.is_dir() {
        let own: std::collections::HashSet<String> = m["columns"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|c| c["name"].as_str())
            .map(|n| format!("{n}.npy"))
            .chain(std::iter::once("axes.json".to_string()))
            // A sampled sweep's axis values per point.
            .chain(
                m["sampling"]
                    .is_object()
                    .then(|| m["axes"].as_array())
                    .flatten()
                    .into_iter()
                    .flatten()
                    .filter_map(|a| a["key"].as_str())
                    .map(super::npy::axis_file),
            )
            .collect();
        // The per-wheel arrays' folder, when the manifest lists it.
        let wheels = format!("{}/{}", super::npy::FOLDER, super::npy::WHEELS);
        let own_wheels = files.contains_key(&wheels);
        let mut inside: Vec<String> = std::fs::read_dir(&npy)
            .map_err(|e| format!("cannot list {}: {e}", npy.display()))?
            .filter_map(|e| e.ok())
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
                let file = e.file_type().is_ok_and(|t| t.is_file());
                !(file && own.contains(&name) || is_dir && own_wheels && name == super::npy::WHEELS)
            })
            .map(|e| format!("{}/{}", super::npy::FOLDER, e.file_name().to_string_lossy()))
            .collect();
        let wheels_dir = path.join(&wheels);
        if own_wheels && wheels_dir.is_dir() {
            let own: std::collections::HashSet<String> = m["wheel_columns"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|c| c["name"].as_str())
                .map(|n| format!("{n}.npy"))
                .collect();
            inside.extend(
                std::fs::read_dir(&wheels_dir)
                    .map_err(|e| format!("cannot list {}: {e}", wheels_dir.display()))?
                    .filter_map(|e| e.ok())
                    .filter(|e| {
                        !(e.file_type().is_ok_and(|t| t.is_file())
                            && own.contains(&*e.file_name().to_string_lossy()))
                    })
                    .map(|e| format!("{wheels}/{}", e.file_name().to_string_lossy())),
            );
        }
        inside.sort();
        foreign.extend(inside);
    }
    // The maps' folder: railsweep draws `NN-<metric>-....png` there (`render` adds
    // more of them); anything else in it is not railsweep's.
    let maps = path.join(crate::map::FOLDER);
    if files.contains_key(crate::map::FOLDER) && maps.is_dir() {
        let mut inside: Vec<String> = std::fs::read_dir(&maps)
            .map_err(|e| format!("cannot list {}: {e}", maps.display()))?
            .filter_map(|e| e.ok())
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                !(e.file_type().is_ok_and(|t| t.is_file()) && crate::map::is_map_name(&name))
            })
            .map(|e| format!("{}/{}", crate::map::FOLDER, e.file_name().to_string_lossy()))
            .collect();
        inside.sort();
        foreign.extend(inside);
    }
    if !foreign.is_empty() {
        return Err(format!(
            "it holds a railsweep result and files railsweep did not write ({})",
            listing(&foreign)
        ));
    }
    let text = |k: &str| m.get(k).and_then(Value::as_str).unwrap_or("").to_string();
    // Where the writing run read the sweep file from (under "run" since the manifest
    // kept the process's fields apart; top-level before).
    let sweep_file = m["run"]["sweep_file"]
        .as_str()
        .map(String::from)
        .unwrap_or_else(|| text("sweep_file"));
    let recorded = m
        .get("sweep_file_canonical")
        .and_then(Value::as_str)
        .map(PathBuf::from)
        .unwrap_or_else(|| sweep_identity(Path::new(&sweep_file)));
    Ok(Occupant::Result(ResultInfo {
        name: text("name"),
        sweep_file,
        same_sweep: recorded == sweep_identity(sweep),
        fingerprint: m
            .get("fingerprint")
            .and_then(Value::as_str)
            .map(String::from),
        complete: m.get("complete").and_then(Value::as_bool).unwrap_or(true),
        manifest: m,
    }))
}

/// What an interrupted run left in the work folder.
#[derive(Clone, Debug)]
pub struct Partial {
    /// Its manifest (`"complete": false` unless only the publication was missed).
    pub manifest: Box<Manifest>,
    /// Whether all batches are in it.
    pub complete: bool,
    /// Batches finished.
    pub batches_done: u64,
    /// Batches in the sweep.
    pub batches: u64,
    /// Length of `variants.csv` after the last finished batch [bytes].
    pub csv_bytes: u64,
    /// Length of `wheels.csv` after it [bytes] (0 without per-wheel columns).
    pub wheels_bytes: u64,
    /// The run's fingerprint.
    pub fingerprint: String,
    /// The process that wrote it.
    pub pid: u64,
    /// When that run started.
    pub started: String,
}

impl OutDir {
    /// The partial result in the work folder, if any (call with the lock held: its
    /// writer is then known to be gone). `Err` when the work folder holds a result
    /// whose manifest cannot be read.
    pub fn partial(&self) -> Result<Option<Partial>, UsageError> {
        let staging = self.staging();
        let m = match Manifest::read(&staging) {
            Ok(m) => m,
            Err(ReadError::Io { .. }) => return Ok(None),
            Err(ReadError::Parse { path, error }) => {
                return Err(UsageError(format!(
                    "{}: the partial result of an earlier run has an unreadable manifest ({error}); remove {} yourself or pass --force",
                    path.display(),
                    self.work.display()
                )))
            }
        };
        Ok(Some(Partial {
            complete: m.complete,
            batches_done: m.batches_done,
            batches: m.batches,
            csv_bytes: m.csv_bytes,
            wheels_bytes: m.wheels_bytes,
            fingerprint: m.fingerprint.clone(),
            pid: m.run.pid.into(),
            started: m.run.started.clone(),
            manifest: Box::new(m),
        }))
    }

    /// Removes the work folder's result (and a leftover old result), keeping the lock:
    /// a fresh start. Only railsweep's own files are there.
    pub fn discard_partial(&self) -> std::io::Result<()> {
        for sub in [RESULT, OLD] {
            let p = self.work.join(sub);
            if p.exists() {
                std::fs::remove_dir_all(&p)?;
            }
        }
        Ok(())
    }
}

/// Why a lock was not taken.
#[derive(Debug)]
pub enum LockError {
    /// Another process holds it (its PID as it wrote it).
    Busy(String),
    /// The lock file could not be created or locked.
    Io(std::io::Error),
}

/// An output folder's advisory lock, held while a run works on it; released when
/// dropped (and by the OS when the process dies, however it dies).
#[derive(Debug)]
pub struct Lock {
    file: File,
    path: PathBuf,
    work: PathBuf,
}

impl Lock {
    /// Takes the lock in `work` (created if missing), writing this process's PID into it.
    pub fn acquire(work: &Path) -> Result<Lock, LockError> {
        use std::io::{Read, Seek, Write};
        let path = work.join(LOCK);
        // A finishing run removes its work folder; a few retries cover that race.
        let mut last = None;
        for _ in 0..10 {
            if let Err(e) = std::fs::create_dir_all(work) {
                last = Some(e);
                continue;
            }
            let mut file = match std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
            {
                Ok(f) => f,
                Err(e) => {
                    last = Some(e);
                    continue;
                }
            };
            match file.try_lock() {
                Ok(()) => {
                    // The file may have been removed by its previous holder between our
                    // open and our lock: then the lock is on a file no one else finds.
                    if !same_file(&file, &path) {
                        continue;
                    }
                    let _ = file.set_len(0);
                    let _ = file.rewind();
                    let _ = writeln!(file, "{}", std::process::id());
                    let _ = file.sync_all();
                    return Ok(Lock {
                        file,
                        path,
                        work: work.to_path_buf(),
                    });
                }
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut pid = String::new();
                    let _ = file.read_to_string(&mut pid);
                    let pid = pid.trim();
                    return Err(LockError::Busy(if pid.is_empty() {
                        "unknown".into()
                    } else {
                        pid.into()
                    }));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(LockError::Io(e)),
            }
        }
        Err(LockError::Io(last.unwrap_or_else(|| {
            std::io::Error::other("the lock file kept disappearing")
        })))
    }

    /// Removes the lock file and the work folder if nothing else is left in it, then
    /// releases the lock (in this order: a run that opened the old file notices it is
    /// gone and starts over, see [`Lock::acquire`]).
    pub fn release_and_remove(self) {
        let _ = std::fs::remove_file(&self.path);
        let _ = std::fs::remove_dir(&self.work);
        drop(self.file);
    }
}

#[cfg(unix)]
fn same_file(f: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (f.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_f: &File, path: &Path) -> bool {
    path.exists()
}

/// Swaps two existing paths in one step (Linux `renameat2(RENAME_EXCHANGE)`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes())?;
    let cb = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: two valid NUL-terminated paths; the call has no other preconditions.
    let r = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<()> {
    Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
}

/// Flushes a folder's entries to disk (after renames), where the OS allows.
pub fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(f) = File::open(dir) {
        let _ = f.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}
