//! Output files written whole or not at all, and nothing left behind when an error or an
//! interrupt stops the work.
//!
//! What happens to an output path, by what it is now:
//!
//! - **Missing, or a regular file:** the output goes into a hidden temporary file beside it
//!   (`.NAME.tmp-PID`), which is renamed over the path once complete. A reader sees the old file or
//!   the new one, never a part.
//! - **A symbolic link:** it is followed, and what it points to is treated by these rules (a
//!   regular file is replaced as above, the link itself stays). A dangling link is refused.
//! - **A FIFO, character device or socket** (`/dev/stdout`, `/dev/null`, a named pipe): never
//!   replaced. The output is streamed into it (opened for appending); an interrupt can then
//!   cut the stream short, which its reader sees as an early end. Paths under `/dev/` and
//!   `/proc/` are always streamed this way, without following their links (`/dev/stdout`
//!   redirected to a file appends to that file rather than replacing it under the shell).
//! - **A directory, block device or anything else:** refused, before any work.
//!
//! Report folders ([`StagedDir`]) are written into a staging folder beside the target
//! (`.NAME.staging-PID`) and swapped in when complete: atomically with `renameat2(RENAME_EXCHANGE)`
//! where the file system has it, else by two renames done while signals wait. The old folder is
//! then removed. A target folder holding anything that is not a report file is refused, so that
//! nothing of the user's is removed with it.
//!
//! A temporary path is removed when its writer is dropped unfinished (an error, an interrupt).
//! Every temporary path is also registered here while it exists, for a program that exits on a
//! signal without unwinding: its signal handler (the CLI's) calls [`interrupt_process`], which sets
//! the process's interrupt flag, removes every registered path and keeps any output from being put
//! in place until the process has exited. A rename that puts an output in place holds the same
//! lock, so a signal during it waits for it to finish: the output is then as before or complete.
//! A caller that stops one piece of work without exiting (the Python package on `Ctrl-C`) gives
//! its writer a stop flag of its own ([`StagedDir::stop_on`]).
//!
//! Every I/O error names its file.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use crate::error::{Error, Result};

mod stale;

/// Temporary paths to remove on a signal.
static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Most threads [`StagedDir::write_all`] writes on at once (the calling one included).
pub const WRITERS: usize = 16;

/// Set once a terminating signal has arrived.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// `.io_err(|| what)` on an I/O result: the error as [`Error::Io`] saying what was being done.
trait IoContext<T> {
    fn io_err(self, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn io_err(self, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| Error::io(what(), e))
    }
}

fn temps() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether the process has been interrupted ([`interrupt_process`]; long loops may stop early on
/// it).
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

fn remove_path(p: &Path) {
    // A directory may still be written into by the main thread: retry until it is gone.
    for _ in 0..50 {
        let r = match std::fs::symlink_metadata(p) {
            Err(_) => return,
            Ok(m) if m.is_dir() => std::fs::remove_dir_all(p),
            Ok(_) => std::fs::remove_file(p),
        };
        if r.is_ok() {
            return;
        }
    }
}

/// Held by [`interrupt_process`]: while it lives no output is put in place and no temporary
/// path is registered (a program holds it until it exits).
pub struct Frozen(#[allow(dead_code)] MutexGuard<'static, Vec<PathBuf>>);

/// Stops every output of the process, for a signal handler that then exits: sets the interrupt
/// flag ([`interrupted`]), waits for a rename in progress, removes every temporary file and staging
/// folder, and returns a guard that keeps anything else from being put in place while it lives.
pub fn interrupt_process() -> Frozen {
    INTERRUPTED.store(true, Ordering::SeqCst);
    // Waits for a rename in progress.
    let list = temps();
    for p in list.iter().rev() {
        remove_path(p);
    }
    Frozen(list)
}

/// A registered temporary file or folder, removed when dropped unless put in place.
struct Temp {
    path: PathBuf,
}

impl Temp {
    /// Registers `path`, created by `make` while signals wait (so a signal cannot slip in
    /// between the creation and the registration).
    fn create<T>(
        path: PathBuf,
        make: impl FnOnce(&Path) -> std::io::Result<T>,
    ) -> std::io::Result<(Self, T)> {
        let mut list = temps();
        let t = make(&path)?;
        list.push(path.clone());
        Ok((Temp { path }, t))
    }

    fn forget(&self, list: &mut Vec<PathBuf>) {
        if let Some(i) = list.iter().rposition(|p| p == &self.path) {
            list.remove(i);
        }
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        let mut list = temps();
        if list.contains(&self.path) {
            remove_path(&self.path);
            self.forget(&mut list);
        }
    }
}

/// How an output path is written (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
enum Target {
    /// Written beside and renamed over this path (missing or a regular file).
    Replace(PathBuf),
    /// Opened and streamed into (FIFO, character device, socket).
    Stream(PathBuf),
}

fn kind_refused(ft: std::fs::FileType) -> Option<&'static str> {
    if ft.is_dir() {
        Some("is a directory")
    } else if ft.is_block_device() {
        Some("is a block device, which is not replaced")
    } else {
        None
    }
}

fn classify(path: &Path) -> Result<Target> {
    let shown = path.display();
    if path.as_os_str().is_empty() {
        return Err(Error::Refused("the output path is empty".into()));
    }
    if path.starts_with("/dev") || path.starts_with("/proc") {
        let m = std::fs::metadata(path).io_err(|| format!("cannot open {shown}"))?;
        if let Some(why) = kind_refused(m.file_type()) {
            return Err(Error::Refused(format!("{shown} {why}")));
        }
        return Ok(Target::Stream(path.to_path_buf()));
    }
    let resolved = match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(Target::Replace(path.into()))
        }
        Err(e) => return Err(e).io_err(|| format!("cannot inspect {shown}")),
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path)
            .io_err(|| format!("{shown} is a symbolic link to nothing that exists"))?,
        Ok(_) => path.to_path_buf(),
    };
    let m = std::fs::metadata(&resolved).io_err(|| format!("cannot inspect {shown}"))?;
    let ft = m.file_type();
    if ft.is_file() {
        Ok(Target::Replace(resolved))
    } else if ft.is_fifo() || ft.is_char_device() || ft.is_socket() {
        Ok(Target::Stream(resolved))
    } else {
        Err(Error::Refused(format!(
            "{shown} {}",
            kind_refused(ft).unwrap_or("is not a regular file")
        )))
    }
}

/// The folder of `path` (`.` for a bare name) and its file name.
fn split(path: &Path) -> Result<(PathBuf, std::ffi::OsString)> {
    let name = path
        .file_name()
        .ok_or_else(|| Error::Refused(format!("{} is not a file path", path.display())))?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    Ok((dir.to_path_buf(), name.to_os_string()))
}

/// An output file being written (see the module docs): created before the work, so that an
/// unwritable path fails at once, and put in place by [`OutFile::finish`]. Dropped unfinished,
/// it leaves the path as it was.
pub struct OutFile {
    /// The path as the user gave it (for messages).
    shown: PathBuf,
    /// Where the finished file goes (`None` when streaming).
    dest: Option<PathBuf>,
    temp: Option<Temp>,
    w: BufWriter<File>,
    /// The first write error, kept until [`OutFile::finish`].
    error: Option<std::io::Error>,
}

impl OutFile {
    /// Opens the output `path` for writing.
    ///
    /// # Errors
    ///
    /// A refused kind of file, or a folder that cannot be written; the message names the path.
    pub fn create(path: &Path) -> Result<Self> {
        let shown = path.to_path_buf();
        match classify(path)? {
            Target::Stream(p) => {
                let f = OpenOptions::new()
                    .append(true)
                    .open(&p)
                    .io_err(|| format!("cannot open {}", shown.display()))?;
                Ok(OutFile {
                    shown,
                    dest: None,
                    temp: None,
                    w: BufWriter::with_capacity(1 << 16, f),
                    error: None,
                })
            }
            Target::Replace(dest) => {
                let (dir, name) = split(&dest)?;
                // What killed writers left beside it (issue 22 item 15).
                stale::remove_stale(&dir, &name);
                let tmp = dir.join(format!(".{}.tmp-{}", name.to_string_lossy(), stale::id()));
                // Truncated if it exists: a temporary file of this name can only be left by
                // this process.
                let (temp, f) = Temp::create(tmp, |p| {
                    OpenOptions::new()
                        .write(true)
                        .create(true)
                        .truncate(true)
                        .open(p)
                })
                .io_err(|| format!("cannot write {}", shown.display()))?;
                Ok(OutFile {
                    shown,
                    dest: Some(dest),
                    temp: Some(temp),
                    w: BufWriter::with_capacity(1 << 16, f),
                    error: None,
                })
            }
        }
    }

    /// Writes `bytes`; returns `false` (and keeps the error for [`OutFile::finish`]) once a write
    /// has failed or a signal has arrived.
    pub fn write(&mut self, bytes: &[u8]) -> bool {
        if self.error.is_some() {
            return false;
        }
        if interrupted() {
            self.error = Some(std::io::Error::from(std::io::ErrorKind::Interrupted));
            return false;
        }
        if let Err(e) = self.w.write_all(bytes) {
            self.error = Some(e);
            return false;
        }
        true
    }

    /// Flushes, syncs and puts the file in place.
    ///
    /// # Errors
    ///
    /// The first write error, or a failed flush or rename; each names the file.
    pub fn finish(mut self) -> Result<()> {
        let shown = self.shown.display().to_string();
        if let Some(e) = self.error.take() {
            return Err(e).io_err(|| format!("cannot write {shown}"));
        }
        self.w.flush().io_err(|| format!("cannot write {shown}"))?;
        let (Some(dest), Some(temp)) = (&self.dest, &self.temp) else {
            return Ok(());
        };
        self.w
            .get_ref()
            .sync_all()
            .io_err(|| format!("cannot write {shown}"))?;
        let mut list = temps();
        // A signal that arrived before this lock was taken wins: the handler removes the
        // temporary file once the lock is released.
        if interrupted() {
            return Err(Error::Interrupted(format!(
                "interrupted before {shown} was complete"
            )));
        }
        std::fs::rename(&temp.path, dest).io_err(|| format!("cannot move {shown} into place"))?;
        temp.forget(&mut list);
        Ok(())
    }
}

/// A report folder being written: a staging folder beside the target, swapped in by
/// [`StagedDir::commit`]. Dropped uncommitted, it is removed and the target stays as it was.
pub struct StagedDir {
    /// The target folder as the user gave it (for messages).
    shown: PathBuf,
    /// The target folder, symbolic links resolved.
    target: PathBuf,
    /// Whether the target existed when staging began.
    existed: bool,
    stage: Temp,
    /// The caller's own stop flag, besides the process's ([`StagedDir::stop_on`]).
    stop: Option<Arc<AtomicBool>>,
    /// A subfolder of the target whose files the new folder keeps ([`StagedDir::create_for`]).
    carry: Option<String>,
}

/// A subfolder of an output folder that a new folder keeps: its name, and which file names it may
/// hold (hidden names, temporary files of its own writers, are allowed and not kept).
pub struct Carried<'a> {
    /// The subfolder's name.
    pub name: &'a str,
    /// Which of its file names are its own.
    pub is_own: &'a dyn Fn(&str) -> bool,
}

impl StagedDir {
    /// Checks the target folder `dir` and creates the staging folder beside it (which also
    /// checks that it can be written). `is_output(name)` says which file names the command
    /// writes; a target holding anything else is refused.
    ///
    /// # Errors
    ///
    /// The target is not a folder, holds other files, or its parent cannot be created or
    /// written; the message names the path.
    pub fn create(dir: &Path, is_output: impl Fn(&str) -> bool) -> Result<Self> {
        Self::create_for(dir, "report", &is_output, None)
    }

    /// [`StagedDir::create`] for a folder of `kind` (`study`: refusals say "not a study file")
    /// that may also hold the subfolder `carried` (a study's `shards/`), whose files the new
    /// folder keeps: they are linked (or, where links are not possible, copied) into the staging
    /// folder at [`StagedDir::commit`], so the swap replaces everything else and the subfolder
    /// is as it was. The subfolder may hold only its own files.
    ///
    /// # Errors
    ///
    /// As [`StagedDir::create`]; also a carried subfolder that holds other files.
    pub fn create_for(
        dir: &Path,
        kind: &str,
        is_output: &dyn Fn(&str) -> bool,
        carried: Option<&Carried<'_>>,
    ) -> Result<Self> {
        let shown = dir.to_path_buf();
        let s = shown.display();
        let (target, existed) = check_target(dir, kind, is_output, carried)?;
        if target.file_name().is_none() {
            return Err(Error::Refused(format!(
                "output directory {s} cannot be replaced; name a directory below it"
            )));
        }
        let (parent, name) = split(&target)?;
        std::fs::create_dir_all(&parent)
            .io_err(|| format!("cannot create output directory {s}"))?;
        // What killed writers left beside it (issue 22 item 15).
        stale::remove_stale(&parent, &name);
        let stage = parent.join(format!(
            ".{}.staging-{}",
            name.to_string_lossy(),
            stale::id()
        ));
        // A staging folder of this name can only be left by this process.
        remove_path(&stage);
        let (stage, ()) = Temp::create(stage, |p| std::fs::create_dir(p))
            .io_err(|| format!("cannot create output directory {s}"))?;
        Ok(StagedDir {
            shown,
            target,
            existed,
            stage,
            stop: None,
            carry: carried.map(|c| c.name.to_string()),
        })
    }

    /// Stops writing once `flag` is set, as on an interrupt of the process: no further file is
    /// written, [`StagedDir::commit`] fails and the target stays as it was.
    #[must_use]
    pub fn stop_on(mut self, flag: Arc<AtomicBool>) -> Self {
        self.stop = Some(flag);
        self
    }

    /// Whether the process was interrupted or the caller's stop flag is set.
    pub fn stopped(&self) -> bool {
        interrupted() || self.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
    }

    /// The target folder as the user gave it.
    pub fn target_path(&self) -> &Path {
        &self.shown
    }

    /// Writes the file `name` into the staging folder.
    ///
    /// # Errors
    ///
    /// A failed write or an interrupt; the message names the file as it will be in the target.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<()> {
        let shown = self.shown.join(name);
        if self.stopped() {
            return Err(Error::Interrupted(format!(
                "interrupted before writing {}",
                shown.display()
            )));
        }
        let mut f = File::create(self.stage.path.join(name))
            .io_err(|| format!("cannot write {}", shown.display()))?;
        f.write_all(bytes)
            .and_then(|()| f.sync_all())
            .io_err(|| format!("cannot write {}", shown.display()))
    }

    /// Writes every file `(name, bytes)` of `files` into the staging folder as
    /// [`StagedDir::write`] does (each synced), on the calling thread and up to
    /// [`WRITERS`]` - 1` threads of its own at once. A sync waits on the disk, not on a core, and
    /// the file system commits concurrent syncs together: the report's 78 files take a few
    /// commits instead of 78 in a row (0.37 s written one after the other, about 0.03 s this way
    /// on this machine's disk). Once a file fails no further one is begun.
    ///
    /// # Errors
    ///
    /// As [`StagedDir::write`]: of the files that failed, the first in `files`' order.
    pub fn write_all(&self, files: &[(&str, &[u8])]) -> Result<()> {
        use std::sync::atomic::AtomicUsize;
        let next = AtomicUsize::new(0);
        let failed = AtomicBool::new(false);
        let work = || {
            let mut errors = Vec::new();
            while !failed.load(Ordering::Relaxed) {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(name, bytes)) = files.get(i) else {
                    break;
                };
                if let Err(e) = self.write(name, bytes) {
                    failed.store(true, Ordering::Relaxed);
                    errors.push((i, e));
                }
            }
            errors
        };
        let mut errors = std::thread::scope(|s| {
            // A thread that cannot be started leaves its files to the others.
            let helpers: Vec<_> = (1..WRITERS.min(files.len()))
                .map_while(|_| std::thread::Builder::new().spawn_scoped(s, work).ok())
                .collect();
            let mut errors = work();
            for h in helpers {
                match h.join() {
                    Ok(e) => errors.extend(e),
                    Err(panic) => std::panic::resume_unwind(panic),
                }
            }
            errors
        });
        errors.sort_by_key(|(i, _)| *i);
        match errors.into_iter().next() {
            Some((_, e)) => Err(e),
            None => Ok(()),
        }
    }

    /// Opens the file `name` in the staging folder for streaming ([`OutFile`]: written whole
    /// into the staging folder; messages name the file as it will be in the target).
    ///
    /// # Errors
    ///
    /// An interrupt, or a file that cannot be created.
    pub fn create_file(&self, name: &str) -> Result<OutFile> {
        let shown = self.shown.join(name);
        if self.stopped() {
            return Err(Error::Interrupted(format!(
                "interrupted before writing {}",
                shown.display()
            )));
        }
        let mut f = OutFile::create(&self.stage.path.join(name))?;
        f.shown = shown;
        Ok(f)
    }

    /// Links (or copies) the files of the carried subfolder of the target into the staging
    /// folder; hidden names are not kept.
    fn carry_over(&self, name: &str) -> Result<()> {
        let from = self.target.join(name);
        if !from.is_dir() {
            return Ok(());
        }
        let to = self.stage.path.join(name);
        let shown = self.shown.join(name);
        let s = shown.display();
        std::fs::create_dir(&to).io_err(|| format!("cannot keep {s}"))?;
        for e in std::fs::read_dir(&from).io_err(|| format!("cannot read {s}"))? {
            let e = e.io_err(|| format!("cannot read {s}"))?;
            let n = e.file_name();
            if n.to_string_lossy().starts_with('.') || !e.file_type().is_ok_and(|t| t.is_file()) {
                continue;
            }
            let (src, dst) = (e.path(), to.join(&n));
            if std::fs::hard_link(&src, &dst).is_err() {
                std::fs::copy(&src, &dst)
                    .io_err(|| format!("cannot keep {}", shown.join(&n).display()))?;
            }
        }
        Ok(())
    }

    /// Puts the staging folder in place of the target; the old target is removed.
    ///
    /// # Errors
    ///
    /// A failed rename (the target is then as it was); the message names the folder.
    pub fn commit(self) -> Result<()> {
        let s = self.shown.display().to_string();
        let mut list = temps();
        if self.stopped() {
            return Err(Error::Interrupted(format!(
                "interrupted before the report in {s} was complete"
            )));
        }
        // Under the lock: a signal waits, then removes the staging folder with what was kept.
        if let Some(c) = &self.carry {
            self.carry_over(c)?;
        }
        if !self.existed {
            std::fs::rename(&self.stage.path, &self.target)
                .io_err(|| format!("cannot move the report into {s}"))?;
            self.stage.forget(&mut list);
            return Ok(());
        }
        if exchange(&self.stage.path, &self.target).is_ok() {
            // The staging path now holds the old folder: still registered, removed on drop.
            drop(list);
            return Ok(());
        }
        let (parent, name) = split(&self.target)?;
        let old = parent.join(format!(".{}.old-{}", name.to_string_lossy(), stale::id()));
        std::fs::rename(&self.target, &old).io_err(|| format!("cannot move the old {s} aside"))?;
        list.push(old.clone());
        if let Err(e) = std::fs::rename(&self.stage.path, &self.target) {
            // Put the old folder back.
            let _ = std::fs::rename(&old, &self.target);
            list.retain(|p| p != &old);
            return Err(e).io_err(|| format!("cannot move the report into {s}"));
        }
        self.stage.forget(&mut list);
        drop(list);
        let _old = Temp { path: old };
        Ok(())
    }
}

/// Checks an output folder as [`StagedDir::create_for`] does, without staging anything: for a
/// command that writes into a subfolder of it (`study --shard`, into `shards/`), so that a
/// folder of the user's is refused the same way. A folder that does not exist passes.
///
/// # Errors
///
/// As [`StagedDir::create_for`].
pub fn check_output_dir(
    dir: &Path,
    kind: &str,
    is_output: &dyn Fn(&str) -> bool,
    carried: Option<&Carried<'_>>,
) -> Result<()> {
    check_target(dir, kind, is_output, carried).map(|_| ())
}

/// The target folder of [`StagedDir::create_for`] with its links resolved, and whether it exists,
/// once checked.
fn check_target(
    dir: &Path,
    kind: &str,
    is_output: &dyn Fn(&str) -> bool,
    carried: Option<&Carried<'_>>,
) -> Result<(PathBuf, bool)> {
    let s = dir.display();
    let (target, existed) = match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => (dir.to_path_buf(), false),
        Err(e) => return Err(e).io_err(|| format!("cannot create output directory {s}")),
        Ok(m) => {
            let t = if m.file_type().is_symlink() {
                std::fs::canonicalize(dir).io_err(|| {
                    format!("output directory {s} is a symbolic link to nothing that exists")
                })?
            } else {
                dir.to_path_buf()
            };
            if !std::fs::metadata(&t).is_ok_and(|m| m.is_dir()) {
                return Err(Error::Refused(format!(
                    "output directory {s} exists and is not a directory"
                )));
            }
            (t, true)
        }
    };
    if existed {
        // A mount point can only fail the final rename: refused before any work (issue 22
        // item 16: `report --out` on a mount point failed after 8 s of compute).
        if is_mount_point(&target) {
            return Err(Error::Refused(format!(
                "output directory {s} is a mount point, which cannot be replaced; name a \
                 directory inside it"
            )));
        }
        let entries = std::fs::read_dir(&target).io_err(|| format!("cannot read {s}"))?;
        for e in entries {
            let e = e.io_err(|| format!("cannot read {s}"))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let regular = e.file_type().is_ok_and(|t| t.is_file());
            if let Some(c) = carried.filter(|c| c.name == name) {
                if e.file_type().is_ok_and(|t| t.is_dir()) {
                    check_own_files(&e.path(), c)?;
                    continue;
                }
            }
            if !regular || !is_output(&name) {
                return Err(Error::Refused(format!(
                    "output directory {s} holds `{name}`, which is not a {kind} file; \
                     use a new or empty directory"
                )));
            }
        }
    }
    Ok((target, existed))
}

/// Refuses a carried subfolder that holds anything but its own files (hidden names aside).
fn check_own_files(dir: &Path, c: &Carried<'_>) -> Result<()> {
    let s = dir.display();
    for e in std::fs::read_dir(dir).io_err(|| format!("cannot read {s}"))? {
        let e = e.io_err(|| format!("cannot read {s}"))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        if !e.file_type().is_ok_and(|t| t.is_file()) || !(c.is_own)(&name) {
            return Err(Error::Refused(format!(
                "{s} holds `{name}`, which is not one of its files; use a new or empty directory"
            )));
        }
    }
    Ok(())
}

/// Swaps two paths atomically (Linux `renameat2` with `RENAME_EXCHANGE`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use rustix::fs::{renameat_with, RenameFlags, CWD};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(std::io::Error::from)
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<()> {
    Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
}

/// Whether `dir` (an existing folder) is a mount point: its filesystem differs from its parent's,
/// or `/proc/self/mountinfo` lists it (a bind mount of the same filesystem).
pub(crate) fn is_mount_point(dir: &std::path::Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    let Ok(real) = std::fs::canonicalize(dir) else {
        return false;
    };
    let Some(parent) = real.parent() else {
        return true; // the root
    };
    if let (Ok(a), Ok(b)) = (std::fs::metadata(&real), std::fs::metadata(parent)) {
        if a.dev() != b.dev() {
            return true;
        }
    }
    // Octal escapes (`\040` for a space) as the kernel writes them.
    let unescape = |s: &str| -> String {
        let b = s.as_bytes();
        let mut out = Vec::with_capacity(b.len());
        let mut i = 0;
        while i < b.len() {
            if b[i] == b'\\' && i + 3 < b.len() && b[i + 1..i + 4].iter().all(u8::is_ascii_digit) {
                let v = (b[i + 1] - b'0') * 64 + (b[i + 2] - b'0') * 8 + (b[i + 3] - b'0');
                out.push(v);
                i += 4;
            } else {
                out.push(b[i]);
                i += 1;
            }
        }
        String::from_utf8_lossy(&out).into_owned()
    };
    std::fs::read_to_string("/proc/self/mountinfo").is_ok_and(|m| {
        m.lines()
            .filter_map(|l| l.split(' ').nth(4))
            .any(|p| std::path::Path::new(&unescape(p)) == real)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_staged_folder_is_swapped_in_whole() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("rep");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("index.html"), "old").unwrap();
        let dir = StagedDir::create(&out, |n| n.ends_with(".html")).unwrap();
        dir.write("index.html", b"new").unwrap();
        // Until the commit the old folder is untouched.
        assert_eq!(std::fs::read(out.join("index.html")).unwrap(), b"old");
        dir.commit().unwrap();
        assert_eq!(std::fs::read(out.join("index.html")).unwrap(), b"new");
        assert_eq!(names(tmp.path()), ["rep"]);
    }

    #[test]
    fn a_stop_flag_leaves_the_target_as_it_was_and_nothing_beside_it() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("rep");
        let flag = Arc::new(AtomicBool::new(false));
        let dir = StagedDir::create(&out, |_| true)
            .unwrap()
            .stop_on(flag.clone());
        dir.write("a.csv", b"1").unwrap();
        flag.store(true, Ordering::SeqCst);
        assert!(matches!(
            dir.write("b.csv", b"2"),
            Err(Error::Interrupted(_))
        ));
        assert!(matches!(dir.commit(), Err(Error::Interrupted(_))));
        assert!(names(tmp.path()).is_empty(), "{:?}", names(tmp.path()));
    }

    #[test]
    fn a_folder_with_other_files_is_refused_before_any_work() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join("notes.txt"), "mine").unwrap();
        let e = StagedDir::create(tmp.path(), |n| n == "index.html")
            .err()
            .unwrap();
        assert!(matches!(e, Error::Refused(_)));
        assert!(e.to_string().contains("notes.txt"), "{e}");
        assert_eq!(names(tmp.path()), ["notes.txt"]);
    }

    #[test]
    fn an_unfinished_file_is_removed_and_a_finished_one_put_in_place() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("x.csv");
        {
            let mut f = OutFile::create(&p).unwrap();
            assert!(f.write(b"partial"));
        }
        assert!(names(tmp.path()).is_empty());
        let mut f = OutFile::create(&p).unwrap();
        assert!(f.write(b"whole"));
        f.finish().unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"whole");
        assert_eq!(names(tmp.path()), ["x.csv"]);
    }

    #[test]
    fn mount_points_are_found_and_refused_as_output_folders() {
        let tmp = std::env::temp_dir().join(format!("dfstab-mount-test-{}", std::process::id()));
        std::fs::create_dir_all(&tmp).unwrap();
        assert!(!is_mount_point(&tmp));
        assert!(StagedDir::create(&tmp, |_| true).is_ok());
        std::fs::remove_dir(&tmp).unwrap();
        // The root is one everywhere; /proc where it is mounted.
        assert!(is_mount_point(std::path::Path::new("/")));
        let proc = std::path::Path::new("/proc");
        if std::fs::read_to_string("/proc/self/mountinfo").is_ok_and(|m| m.contains(" /proc ")) {
            assert!(is_mount_point(proc));
            let e = StagedDir::create(proc, |_| true)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains("mount point"), "{e}");
        }
    }
}
