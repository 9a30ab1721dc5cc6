//! Writing the participation log so that an acknowledged record is never
//! lost.
//!
//! # Guarantees
//!
//! 1. **One append per event.** An event is serialised to one line (JSON
//!    escapes every newline inside strings) and the line with its `\n` is
//!    handed to the operating system in a single `write` call on a file
//!    opened for appending. A line is therefore either wholly in the file or
//!    not at all, except after a power cut or a kernel crash, which can leave
//!    the last line cut short (see 4).
//! 2. **Synced before saved.** [`LogWriter::record`] returns its [`Ack`] only
//!    after the line was written *and* `sync_data` (`fsync`/`fdatasync`,
//!    `FlushFileBuffers` on Windows) returned success. The front ends say
//!    "saved" only on an `Ack`. A new log file's directory is synced too, so
//!    the file itself survives a power cut.
//! 3. **Failures hold, never drop.** If the write or the sync fails (read-only
//!    file or file system, disk full, I/O error), the event stays in an
//!    in-memory queue, in order, and the error is returned and shown
//!    ([`LogWriter::status`]). Every later [`record`](LogWriter::record) and
//!    every [`retry`](LogWriter::retry) first writes the queue, oldest first,
//!    so the order of the log is the order of the answers. A failed sync may
//!    have put the line on disk anyway, so a retry can write a line twice: a
//!    duplicate is harmless (the report tool merges lines with the same
//!    [`Event::identity`]), a loss is not. A short write (the disk filled up
//!    in the middle of a line) is cut back off the file before anything else
//!    is written, so a partial line never runs into the next one. Quitting
//!    with a non-empty queue must be confirmed:
//!    [`LogWriter::has_unsaved`] and [`LogWriter::quit_warning`].
//! 4. **Torn last lines are moved aside, not dropped.** On open
//!    ([`open_log`](super::open_log)), a last line without its final newline,
//!    or a last line that is not a valid event, is appended to a sidecar file
//!    `<log>.torn-<UTC time>` (synced, with its directory), and only then is
//!    the log truncated to its last complete line (synced). The move is
//!    reported in a [`Recovery`]. A crash between the two
//!    steps leaves the tail in both places and the next open moves it again:
//!    a copy too many, never one too few. Bad lines in the *middle* of the log
//!    are left where they are; the report tool flags them.
//! 5. **One lab per log.** The log file is locked exclusively
//!    ([`File::try_lock`]: `flock` on Linux and macOS, `LockFileEx` on
//!    Windows) before anything is read or written. A second lab on the same
//!    log gets [`LogError::Locked`], naming the file, and does not start
//!    writing. The lock goes with the process, so a crashed lab never leaves
//!    a stale lock behind.
//!
//! # Network home directories (NFS, SMB)
//!
//! Advisory locks over the network may be unsupported or unreliable. On
//! Linux NFS, `flock` is emulated with NLM byte-range locks: it works where
//! the lock daemon runs and fails with "no locks available" where it does
//! not. On SMB mounts the lock may be purely local, so two machines do not
//! see each other's locks at all. O_APPEND is also not atomic between two
//! NFS clients.
//!
//! When the lock call fails with an *error* (unsupported, no locks
//! available), as opposed to "held by someone else", the lab **proceeds
//! with a visible warning** ([`FileSink::lock_warning`], also in the
//! `Recovery`). Refusing would leave every student whose home directory is
//! on the network unable to save a single answer, which is the loss this
//! module exists to prevent; proceeding risks only the case of one student
//! running two labs on one log at the same moment, which the warning tells
//! them not to do, and even then each line is still one write and a
//! damaged line is flagged by the report tool, not silently counted. When a
//! network lock silently does nothing (SMB), the same holds without the
//! warning: the log is protected against two labs on one machine only.
//!
//! On Windows the lock is mandatory: while a lab runs, another process (such
//! as `shadelab export`) cannot read the log and gets a sharing-violation
//! error; export after quitting the lab.

use std::collections::VecDeque;
use std::fmt;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::event::Event;
use super::store::{self, Recovery};

/// Where log lines go: the log file, or a test double of it.
///
/// Contract: `append` writes the whole buffer in one operation or fails
/// leaving none of it behind; `sync` makes everything appended so far
/// durable, and only its success lets the writer acknowledge a record.
pub trait Sink {
    /// Appends `buf` (one log line with its `\n`) in one write.
    fn append(&mut self, buf: &[u8]) -> io::Result<()>;
    /// Makes every appended byte durable (survives a crash or power cut).
    fn sync(&mut self) -> io::Result<()>;
    /// The log's path, for messages.
    fn location(&self) -> &Path;
}

/// The real log file: opened for appending (created if missing), locked
/// exclusively, recovered on open, synced with `sync_data`.
///
/// If the file cannot be opened (read-only, missing permission) the sink is
/// *closed* and every `append` tries to open it again, so that fixing the
/// permission and retrying saves the held answers.
#[derive(Debug)]
pub struct FileSink {
    path: PathBuf,
    student: String,
    file: Option<File>,
    lock_warning: Option<String>,
    /// A short write left `n` bytes after `before`: cut them off before the
    /// next append.
    partial: Option<(u64, u64)>,
    late: Vec<Recovery>,
}

impl FileSink {
    /// Opens, locks and recovers the log at `path` (creating it and its
    /// directories if missing). `student` is the id the lab runs as; lines
    /// of other ids are reported in the [`Recovery`].
    ///
    /// # Errors
    /// [`LogError::Locked`] if another lab holds the lock,
    /// [`LogError::NotALog`] if the file is plainly something else,
    /// [`LogError::Open`] or [`LogError::Recover`] on I/O failure.
    pub fn open(path: &Path, student: &str) -> Result<(Self, Recovery), LogError> {
        let (file, lock_warning, recovery) = open_locked(path, student)?;
        let sink = Self {
            path: path.to_path_buf(),
            student: student.to_string(),
            file: Some(file),
            lock_warning,
            partial: None,
            late: Vec::new(),
        };
        Ok((sink, recovery))
    }

    /// A sink whose file is not open yet; the first append opens it.
    pub(super) fn closed(path: &Path, student: &str) -> Self {
        Self {
            path: path.to_path_buf(),
            student: student.to_string(),
            file: None,
            lock_warning: None,
            partial: None,
            late: Vec::new(),
        }
    }

    /// The log file's path.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the file is open (it is not after a failed open).
    #[must_use]
    pub fn is_open(&self) -> bool {
        self.file.is_some()
    }

    /// Set when the exclusive lock could not be taken because locking is
    /// unsupported (typically a network home directory): the lab runs on,
    /// and the front end shows this.
    #[must_use]
    pub fn lock_warning(&self) -> Option<&str> {
        self.lock_warning.as_deref()
    }

    /// Recoveries done by a late open (after the first open failed), for the
    /// front end to report; emptied by the call.
    pub fn take_late_recoveries(&mut self) -> Vec<Recovery> {
        std::mem::take(&mut self.late)
    }

    fn file(&mut self) -> io::Result<&mut File> {
        if self.file.is_none() {
            let (file, warning, recovery) =
                open_locked(&self.path, &self.student).map_err(LogError::into_io)?;
            self.lock_warning = warning;
            if recovery.torn.is_some() || !recovery.other_students.is_empty() {
                self.late.push(recovery);
            }
            self.file = Some(file);
        }
        // Just set if it was missing.
        self.file
            .as_mut()
            .ok_or_else(|| io::Error::other("log file not open"))
    }

    /// Cuts off the bytes a short write left, unless someone else has
    /// appended after them (possible only without the lock), in which case
    /// the partial line stays for the report tool to flag.
    fn repair_partial(&mut self) -> io::Result<()> {
        let Some((before, n)) = self.partial else {
            return Ok(());
        };
        let file = self.file()?;
        let len = file.seek(SeekFrom::End(0))?;
        if len == before + n {
            file.set_len(before)?;
            file.sync_all()?;
        }
        self.partial = None;
        Ok(())
    }
}

impl Sink for FileSink {
    fn append(&mut self, buf: &[u8]) -> io::Result<()> {
        self.repair_partial()?;
        let file = self.file()?;
        // O_APPEND puts the write at the end anyway (on Unix); the seek
        // gives the length to cut back to, and is what appends on Windows.
        let before = file.seek(SeekFrom::End(0))?;
        let n = file.write(buf)?;
        if n == buf.len() {
            return Ok(());
        }
        self.partial = Some((before, n as u64));
        let repaired = self.repair_partial();
        let msg = format!(
            "only {n} of {} bytes were written (is the disk full?){}",
            buf.len(),
            match repaired {
                Ok(()) => String::new(),
                Err(e) => format!("; the partial line could not be removed yet ({e})"),
            }
        );
        Err(io::Error::new(io::ErrorKind::StorageFull, msg))
    }

    fn sync(&mut self) -> io::Result<()> {
        self.file()?.sync_data()
    }

    fn location(&self) -> &Path {
        &self.path
    }
}

/// Opens `path` for reading and appending, locks it and recovers it.
fn open_locked(path: &Path, student: &str) -> Result<(File, Option<String>, Recovery), LogError> {
    let open_err = |source| LogError::Open {
        path: path.to_path_buf(),
        source,
    };
    let created_dirs = store::create_parent_dirs(path).map_err(open_err)?;
    let mut options = OpenOptions::new();
    options.read(true);
    // Unix: O_APPEND, and ftruncate works on the same descriptor. Windows:
    // an append-only handle cannot be truncated, so write at the end after a
    // seek, which the exclusive lock makes equivalent.
    if cfg!(unix) {
        options.append(true);
    } else {
        options.write(true);
    }
    let (mut file, created) = match options.clone().create_new(true).open(path) {
        Ok(f) => (f, true),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
            (options.open(path).map_err(open_err)?, false)
        }
        Err(e) => return Err(open_err(e)),
    };
    let lock_warning = match file.try_lock() {
        Ok(()) => None,
        Err(TryLockError::WouldBlock) => {
            return Err(LogError::Locked {
                path: path.to_path_buf(),
            });
        }
        Err(TryLockError::Error(e)) => Some(format!(
            "{}: the log could not be locked ({e}), as is usual on network home \
             directories; it is used unlocked: do not run two Shading Labs on it at once",
            path.display()
        )),
    };
    if created {
        store::sync_new_entry(path, &created_dirs).map_err(open_err)?;
    }
    let mut recovery = store::recover(&mut file, path, student)?;
    recovery.lock_warning.clone_from(&lock_warning);
    Ok((file, lock_warning, recovery))
}

/// The acknowledgement that a record is on disk (written and synced).
#[must_use]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ack {
    /// The record's number in this writer: 0 for the first `record` call.
    pub seq: u64,
    /// Earlier held records that were saved, in order, before this one.
    pub also_saved: usize,
}

/// What the front ends show about the log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Status {
    /// Every record so far is on disk.
    Saved,
    /// `pending` records are held in memory; `error` is the last failure.
    NotSaved { pending: usize, error: String },
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Saved => f.write_str("saved"),
            Status::NotSaved { pending, error } => {
                write!(f, "NOT SAVED ({pending} waiting): {error}")
            }
        }
    }
}

/// What went wrong with the log. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error(
        "{}: this log is in use by another running Shading Lab (it is locked); \
         quit that one first, or pass --log with another file",
        path.display()
    )]
    Locked { path: PathBuf },
    #[error(
        "{}: does not look like a Shading Lab log (no line of it is a log event); \
         not touching it: pass --log with another file",
        path.display()
    )]
    NotALog { path: PathBuf },
    #[error("{}: cannot open the log: {source}", path.display())]
    Open { path: PathBuf, source: io::Error },
    #[error("{}: cannot read the log: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    #[error(
        "{}: its torn last line cannot be moved aside into {}: {source}; \
         nothing is written to the log until it can",
        path.display(), sidecar.display()
    )]
    Recover {
        path: PathBuf,
        sidecar: PathBuf,
        source: io::Error,
    },
    #[error(
        "{}: not saved: {source}; {pending} record(s) held in memory, retried with \
         the next answer or on retry",
        path.display()
    )]
    NotSaved {
        path: PathBuf,
        source: io::Error,
        pending: usize,
    },
    #[error("{}: already exists; not overwritten (ask to replace it)", path.display())]
    ExportExists { path: PathBuf },
    #[error("cannot export {} to {}: {source}", src.display(), dst.display())]
    Export {
        src: PathBuf,
        dst: PathBuf,
        source: io::Error,
    },
}

impl LogError {
    /// As an I/O error of a sink, worded without the path (the writer's
    /// message adds it).
    fn into_io(self) -> io::Error {
        match self {
            LogError::Locked { .. } => io::Error::new(
                io::ErrorKind::WouldBlock,
                "it is locked by another running Shading Lab",
            ),
            LogError::NotALog { .. } => io::Error::new(
                io::ErrorKind::InvalidData,
                "it does not look like a Shading Lab log",
            ),
            LogError::Open { source, .. } => {
                io::Error::new(source.kind(), format!("cannot open it ({source})"))
            }
            LogError::Recover {
                sidecar, source, ..
            } => io::Error::new(
                source.kind(),
                format!(
                    "cannot move its torn last line aside into {} ({source})",
                    sidecar.display()
                ),
            ),
            other => io::Error::other(other.to_string()),
        }
    }
}

struct Held {
    seq: u64,
    /// The line with its `\n`.
    line: String,
}

/// Appends events to a [`Sink`] with the guarantees of this module: one
/// write per line, acknowledged only after the sync, held in order on
/// failure.
pub struct LogWriter<S: Sink> {
    sink: S,
    held: VecDeque<Held>,
    next_seq: u64,
    status: Status,
}

impl<S: Sink> LogWriter<S> {
    /// A writer on `sink`, with nothing held.
    #[must_use]
    pub fn new(sink: S) -> Self {
        Self {
            sink,
            held: VecDeque::new(),
            next_seq: 0,
            status: Status::Saved,
        }
    }

    /// A writer whose log could not be opened: the status shows `error`
    /// until a record or retry gets through.
    pub(super) fn failing(sink: S, error: String) -> Self {
        let mut w = Self::new(sink);
        w.status = Status::NotSaved { pending: 0, error };
        w
    }

    /// Writes `event` as one line (after any held records) and syncs it.
    ///
    /// # Errors
    /// [`LogError::NotSaved`]: the event (and any earlier held ones) is held
    /// in memory and written by the next `record` or [`retry`](Self::retry).
    pub fn record(&mut self, event: &Event) -> Result<Ack, LogError> {
        let seq = self.next_seq;
        self.next_seq += 1;
        let mut line = event.to_line();
        line.push('\n');
        let also_saved = self.held.len();
        self.held.push_back(Held { seq, line });
        self.flush()?;
        Ok(Ack { seq, also_saved })
    }

    /// Writes the held records, oldest first; returns how many were saved.
    ///
    /// # Errors
    /// [`LogError::NotSaved`] if one fails; it and those after it stay held.
    pub fn retry(&mut self) -> Result<usize, LogError> {
        let n = self.held.len();
        self.flush()?;
        Ok(n)
    }

    fn flush(&mut self) -> Result<(), LogError> {
        // With nothing held, an earlier failure to open stays shown: the
        // file has not been reached since.
        let reached = !self.held.is_empty();
        while let Some(front) = self.held.front() {
            let done = self
                .sink
                .append(front.line.as_bytes())
                .and_then(|()| self.sink.sync());
            if let Err(source) = done {
                let path = self.sink.location().to_path_buf();
                let pending = self.held.len();
                self.status = Status::NotSaved {
                    pending,
                    error: format!("{}: {source}", path.display()),
                };
                return Err(LogError::NotSaved {
                    path,
                    source,
                    pending,
                });
            }
            self.held.pop_front();
        }
        if reached {
            self.status = Status::Saved;
        }
        Ok(())
    }

    /// How many records are held in memory, not yet on disk.
    #[must_use]
    pub fn pending(&self) -> usize {
        self.held.len()
    }

    /// Whether quitting now would lose records: the front ends ask this
    /// before quitting and show [`quit_warning`](Self::quit_warning).
    #[must_use]
    pub fn has_unsaved(&self) -> bool {
        !self.held.is_empty()
    }

    /// The warning to confirm before quitting, if anything is unsaved.
    #[must_use]
    pub fn quit_warning(&self) -> Option<String> {
        if self.held.is_empty() {
            return None;
        }
        let error = match &self.status {
            Status::NotSaved { error, .. } => error.as_str(),
            Status::Saved => "not written yet",
        };
        Some(format!(
            "{} answer record(s) are not saved to {} ({error}). Quitting now loses them. \
             Retry after fixing the problem, or quit anyway?",
            self.held.len(),
            self.sink.location().display()
        ))
    }

    /// The held lines (each with its `\n`), oldest first, e.g. to show or
    /// save elsewhere as a last resort.
    pub fn unsaved_lines(&self) -> impl Iterator<Item = &str> {
        self.held.iter().map(|h| h.line.as_str())
    }

    /// The sequence numbers of the held records, oldest first.
    pub fn unsaved_seqs(&self) -> impl Iterator<Item = u64> + '_ {
        self.held.iter().map(|h| h.seq)
    }

    /// The saved-or-not state for the front ends.
    #[must_use]
    pub fn status(&self) -> &Status {
        &self.status
    }

    /// The sink.
    #[must_use]
    pub fn sink(&self) -> &S {
        &self.sink
    }

    /// The sink, mutably (e.g. [`FileSink::take_late_recoveries`]).
    pub fn sink_mut(&mut self) -> &mut S {
        &mut self.sink
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{EventKind, rfc3339};

    /// A sink in memory that fails while `fail` is set.
    struct Mem {
        data: Vec<u8>,
        fail: Option<io::ErrorKind>,
        fail_sync: bool,
    }

    impl Sink for Mem {
        fn append(&mut self, buf: &[u8]) -> io::Result<()> {
            if let Some(k) = self.fail {
                return Err(io::Error::from(k));
            }
            self.data.extend_from_slice(buf);
            Ok(())
        }
        fn sync(&mut self) -> io::Result<()> {
            if self.fail_sync {
                return Err(io::Error::other("sync failed"));
            }
            Ok(())
        }
        fn location(&self) -> &Path {
            Path::new("mem.jsonl")
        }
    }

    fn ev(step: usize) -> Event {
        let mut e = Event::new(EventKind::StepView, rfc3339(0, 0), "ada", "s");
        e.step = Some(step);
        e
    }

    #[test]
    fn held_records_go_out_in_order_before_the_next() {
        let mut w = LogWriter::new(Mem {
            data: vec![],
            fail: None,
            fail_sync: false,
        });
        assert_eq!(w.record(&ev(0)).map(|a| a.seq).ok(), Some(0));
        w.sink_mut().fail = Some(io::ErrorKind::StorageFull);
        let err = w.record(&ev(1)).err().map(|e| e.to_string());
        assert!(
            err.as_deref().is_some_and(|e| e.contains("mem.jsonl")),
            "{err:?}"
        );
        assert!(w.record(&ev(2)).is_err());
        assert_eq!(w.pending(), 2);
        assert!(w.quit_warning().is_some_and(|q| q.contains("2 answer")));
        assert!(w.status().to_string().starts_with("NOT SAVED (2 waiting)"));
        w.sink_mut().fail = None;
        let ack = w.record(&ev(3));
        assert_eq!(
            ack.ok(),
            Some(Ack {
                seq: 3,
                also_saved: 2
            })
        );
        assert_eq!(w.status(), &Status::Saved);
        assert!(!w.has_unsaved() && w.quit_warning().is_none());
        let text = String::from_utf8(w.sink().data.clone()).unwrap_or_default();
        let steps: Vec<_> = text
            .lines()
            .map(|l| Event::from_line(l).ok().and_then(|e| e.step))
            .collect();
        assert_eq!(steps, [Some(0), Some(1), Some(2), Some(3)]);
    }

    #[test]
    fn a_failed_sync_holds_the_record() {
        let mut w = LogWriter::new(Mem {
            data: vec![],
            fail: None,
            fail_sync: true,
        });
        assert!(w.record(&ev(0)).is_err());
        assert_eq!(w.pending(), 1);
        w.sink_mut().fail_sync = false;
        assert_eq!(w.retry().ok(), Some(1));
        assert_eq!(w.pending(), 0);
    }
}
