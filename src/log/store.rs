//! The log on disk: where it lives, opening it with recovery of a torn last
//! line, reading it back, and exporting a copy for handing in. The
//! guarantees are described in `writer.rs` (and `docs/LOG.md`).

use std::collections::BTreeSet;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::event::{Event, now_rfc3339};
use super::writer::{FileSink, LogError, LogWriter};

/// What opening the log found and did, for the front end to report.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recovery {
    /// The log file.
    pub path: PathBuf,
    /// Complete lines kept that are valid events.
    pub events: usize,
    /// Complete lines kept that are not valid events (left alone; the
    /// report tool flags them).
    pub bad_lines: usize,
    /// The torn last line, moved to a sidecar file.
    pub torn: Option<TornTail>,
    /// Student ids in the log other than the one the lab runs as (a
    /// `--log` pointing at someone else's file?).
    pub other_students: Vec<String>,
    /// The log could not be locked (see the module docs on network home
    /// directories).
    pub lock_warning: Option<String>,
}

/// A torn last line that was moved out of the log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TornTail {
    /// The bytes moved, exactly as they were in the log.
    pub bytes: Vec<u8>,
    /// Where they started in the log, which is its length now.
    pub offset: u64,
    /// The 1-based line number they had.
    pub line: usize,
    /// The file they were appended to, `<log>.torn-<UTC time>`.
    pub sidecar: PathBuf,
}

impl TornTail {
    /// How many bytes were moved.
    #[must_use]
    pub fn byte_len(&self) -> u64 {
        self.bytes.len() as u64
    }

    /// The moved bytes as text (invalid UTF-8 shown as U+FFFD).
    #[must_use]
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.bytes).into_owned()
    }
}

impl Recovery {
    /// One message per thing the student should be told.
    #[must_use]
    pub fn notices(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(t) = &self.torn {
            out.push(format!(
                "{}: line {} was incomplete (the lab was stopped while writing it: a crash or \
                 power cut?); its {} byte(s) were moved to {} and the log continues after \
                 line {}",
                self.path.display(),
                t.line,
                t.byte_len(),
                t.sidecar.display(),
                t.line - 1
            ));
        }
        if !self.other_students.is_empty() {
            out.push(format!(
                "{}: also holds answers of student id(s) {}",
                self.path.display(),
                self.other_students.join(", ")
            ));
        }
        out.extend(self.lock_warning.clone());
        out
    }
}

/// Opens the log at `path` for the lab running as `student`: creates it if
/// missing, locks it, moves a torn last line aside (see [`Recovery`]).
///
/// If the log cannot be opened for writing (read-only file or file system,
/// no permission, an unwritable sidecar), this still returns a writer: its
/// [`status`](LogWriter::status) carries the error, records are held in
/// memory, and every record or retry tries to open the file again.
///
/// # Errors
/// Only where the lab must not write to this file at all:
/// [`LogError::Locked`] (another lab has it) and [`LogError::NotALog`].
pub fn open_log(path: &Path, student: &str) -> Result<(LogWriter<FileSink>, Recovery), LogError> {
    match FileSink::open(path, student) {
        Ok((sink, recovery)) => Ok((LogWriter::new(sink), recovery)),
        Err(e @ (LogError::Locked { .. } | LogError::NotALog { .. })) => Err(e),
        Err(e) => {
            let writer = LogWriter::failing(FileSink::closed(path, student), e.to_string());
            let recovery = Recovery {
                path: path.to_path_buf(),
                ..Recovery::default()
            };
            Ok((writer, recovery))
        }
    }
}

/// Reads the log from the start, moves a torn last line into a sidecar and
/// truncates the log after its last complete line. `file` is locked.
pub(super) fn recover(file: &mut File, path: &Path, student: &str) -> Result<Recovery, LogError> {
    let read_err = |source| LogError::Read {
        path: path.to_path_buf(),
        source,
    };
    let mut recovery = Recovery {
        path: path.to_path_buf(),
        ..Recovery::default()
    };
    // A device or pipe (e.g. `--log /dev/stdout`) has no last line to mend.
    if !file.metadata().map_err(read_err)?.is_file() {
        return Ok(recovery);
    }
    let mut bytes = Vec::new();
    file.seek(SeekFrom::Start(0)).map_err(read_err)?;
    file.read_to_end(&mut bytes).map_err(read_err)?;
    let keep = complete_prefix(&bytes);
    let (events, bad) = parse_lines(&bytes[..keep]);
    let tail = &bytes[keep..];
    if events.is_empty() && (!bad.is_empty() || !plausible_torn_line(tail)) {
        return Err(LogError::NotALog {
            path: path.to_path_buf(),
        });
    }
    recovery.events = events.len();
    recovery.bad_lines = bad.len();
    let students: BTreeSet<&str> = events.iter().map(|(_, e)| e.student.as_str()).collect();
    recovery.other_students = students
        .into_iter()
        .filter(|s| *s != student)
        .map(str::to_string)
        .collect();
    if !tail.is_empty() {
        let sidecar = sidecar_path(path, &now_rfc3339());
        let recover_err = |source| LogError::Recover {
            path: path.to_path_buf(),
            sidecar: sidecar.clone(),
            source,
        };
        // The sidecar is durable before the log loses the bytes.
        append_to_sidecar(&sidecar, tail).map_err(recover_err)?;
        file.set_len(keep as u64).map_err(recover_err)?;
        file.sync_all().map_err(recover_err)?;
        recovery.torn = Some(TornTail {
            bytes: tail.to_vec(),
            offset: keep as u64,
            line: events.len() + bad.len() + 1,
            sidecar,
        });
    }
    Ok(recovery)
}

/// The length of the log without its torn last line: up to the last
/// newline, and without the last complete line if that is not an event.
fn complete_prefix(bytes: &[u8]) -> usize {
    let after_last_newline = |b: &[u8]| b.iter().rposition(|&c| c == b'\n').map_or(0, |i| i + 1);
    match bytes.split_last() {
        None => 0,
        Some((b'\n', body)) => {
            let start = after_last_newline(body);
            if parse_line(&body[start..]).is_ok() {
                bytes.len()
            } else {
                start
            }
        }
        Some(_) => after_last_newline(bytes),
    }
}

/// Whether `tail` can be what a crash leaves of a line the lab wrote: the
/// start of a JSON object, the zeros a power cut can leave, or blank.
fn plausible_torn_line(tail: &[u8]) -> bool {
    match tail.iter().find(|b| !b.is_ascii_whitespace()) {
        None => true,
        Some(b'{') => true,
        Some(_) => tail.iter().all(|&b| b == 0 || b.is_ascii_whitespace()),
    }
}

/// `<log>.torn-<time>`, the time with `-` for `:` so that every platform
/// accepts the name.
fn sidecar_path(log: &Path, rfc3339: &str) -> PathBuf {
    let mut name = log.as_os_str().to_owned();
    name.push(".torn-");
    name.push(rfc3339.replace(':', "-"));
    PathBuf::from(name)
}

/// Appends `tail` to the sidecar (ending it with a newline so that several
/// tails stay apart) and syncs it, and its directory if it is new.
fn append_to_sidecar(sidecar: &Path, tail: &[u8]) -> io::Result<()> {
    let existed = sidecar.exists();
    let mut buf = tail.to_vec();
    if !buf.ends_with(b"\n") {
        buf.push(b'\n');
    }
    let mut f = OpenOptions::new().append(true).create(true).open(sidecar)?;
    f.write_all(&buf)?;
    f.sync_all()?;
    if !existed {
        sync_dir(&parent_dir(sidecar))?;
    }
    Ok(())
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Creates the missing directories above `path`; returns those created.
pub(super) fn create_parent_dirs(path: &Path) -> io::Result<Vec<PathBuf>> {
    let parent = parent_dir(path);
    let missing: Vec<PathBuf> = parent
        .ancestors()
        .take_while(|d| !d.as_os_str().is_empty() && !d.exists())
        .map(Path::to_path_buf)
        .collect();
    if !missing.is_empty() {
        fs::create_dir_all(&parent)?;
    }
    Ok(missing)
}

/// Makes a newly created file's directory entry durable, and those of the
/// directories created for it.
pub(super) fn sync_new_entry(path: &Path, created_dirs: &[PathBuf]) -> io::Result<()> {
    sync_dir(&parent_dir(path))?;
    for d in created_dirs {
        sync_dir(&parent_dir(d))?;
    }
    Ok(())
}

#[cfg(unix)]
fn sync_dir(dir: &Path) -> io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Windows cannot open a directory as a file; NTFS journals the entry.
#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> io::Result<()> {
    Ok(())
}

/// The default log for `student`: `log-<id>.jsonl` in the platform's data
/// directory for `shadelab` (`~/.local/share/shadelab` on Linux,
/// `~/Library/Application Support/shadelab` on macOS,
/// `%APPDATA%\shadelab\data` on Windows). `None` if the platform gives no
/// home directory.
#[must_use]
pub fn default_log_path(student: &str) -> Option<PathBuf> {
    let dirs = directories::ProjectDirs::from("", "", "shadelab")?;
    Some(dirs.data_dir().join(log_file_name(student)))
}

/// `log-<id>.jsonl`: the id as is when it is made of ASCII letters, digits,
/// `.`, `-` and `_` (and at most 64 long), otherwise with every other
/// character as `_`, cut to 64, plus 8 hex digits of its SHA-256 so that two
/// ids never share a file.
#[must_use]
pub fn log_file_name(student: &str) -> String {
    let safe: String = student
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .take(64)
        .collect();
    if safe == student && !safe.is_empty() && !safe.starts_with('.') {
        return format!("log-{safe}.jsonl");
    }
    let hash = Sha256::digest(student.as_bytes());
    let hex: String = hash[..4].iter().map(|b| format!("{b:02x}")).collect();
    format!("log-{safe}-{hex}.jsonl")
}

/// A line of the log that is not a valid event.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadLine {
    /// 1-based line number.
    pub line: usize,
    /// The line (invalid UTF-8 shown as U+FFFD).
    pub text: String,
    /// What is wrong with it.
    pub error: String,
}

/// The events of the log at `path` with their 1-based line numbers, and the
/// lines that are not events (a last line without its newline is one:
/// "torn").
///
/// # Errors
/// [`LogError::Read`] if the file cannot be read (also if it is missing).
// The tuple is the shape the lab's progress and the tests destructure.
#[allow(clippy::type_complexity)]
pub fn read_log(path: &Path) -> Result<(Vec<(usize, Event)>, Vec<BadLine>), LogError> {
    let bytes = fs::read(path).map_err(|source| LogError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(parse_lines(&bytes))
}

fn parse_lines(bytes: &[u8]) -> (Vec<(usize, Event)>, Vec<BadLine>) {
    let mut events = Vec::new();
    let mut bad = Vec::new();
    let segments: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
    let last = segments.len() - 1;
    for (i, seg) in segments.iter().enumerate() {
        let text = || String::from_utf8_lossy(seg).into_owned();
        if i == last {
            if !seg.is_empty() {
                bad.push(BadLine {
                    line: i + 1,
                    text: text(),
                    error: "torn: the last line has no final newline".into(),
                });
            }
            break;
        }
        match parse_line(seg) {
            Ok(e) => events.push((i + 1, e)),
            Err(error) => bad.push(BadLine {
                line: i + 1,
                text: text(),
                error,
            }),
        }
    }
    (events, bad)
}

fn parse_line(line: &[u8]) -> Result<Event, String> {
    let s = std::str::from_utf8(line).map_err(|e| format!("not UTF-8: {e}"))?;
    let s = s.strip_suffix('\r').unwrap_or(s);
    if s.trim().is_empty() {
        return Err("empty line".into());
    }
    Event::from_line(s)
}

/// What [`export`] copied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExportReport {
    pub bytes: u64,
    pub events: usize,
    /// Lines that are not events (copied as they are).
    pub bad_lines: usize,
}

/// Copies the log `src` to `dst` for handing in, byte for byte, and syncs the
/// copy. An existing `dst` is replaced only if `overwrite` (atomically: the
/// old file stays whole until the new one is complete).
///
/// # Errors
/// [`LogError::ExportExists`], [`LogError::Read`] or [`LogError::Export`].
pub fn export(src: &Path, dst: &Path, overwrite: bool) -> Result<ExportReport, LogError> {
    let bytes = fs::read(src).map_err(|source| LogError::Read {
        path: src.to_path_buf(),
        source,
    })?;
    let export_err = |source| LogError::Export {
        src: src.to_path_buf(),
        dst: dst.to_path_buf(),
        source,
    };
    let write_synced = |to: &Path, create_new: bool| -> io::Result<()> {
        let mut f = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .create_new(create_new)
            .open(to)?;
        f.write_all(&bytes)?;
        f.sync_all()
    };
    if overwrite {
        let mut part = dst.as_os_str().to_owned();
        part.push(format!(".part-{}", std::process::id()));
        let part = PathBuf::from(part);
        write_synced(&part, false)
            .and_then(|()| fs::rename(&part, dst))
            .map_err(|e| {
                let _ = fs::remove_file(&part);
                export_err(e)
            })?;
    } else {
        write_synced(dst, true).map_err(|e| {
            if e.kind() == io::ErrorKind::AlreadyExists {
                LogError::ExportExists {
                    path: dst.to_path_buf(),
                }
            } else {
                export_err(e)
            }
        })?;
    }
    sync_dir(&parent_dir(dst)).map_err(export_err)?;
    let (events, bad) = parse_lines(&bytes);
    Ok(ExportReport {
        bytes: bytes.len() as u64,
        events: events.len(),
        bad_lines: bad.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{EventKind, rfc3339};

    fn line(step: usize) -> String {
        let mut e = Event::new(EventKind::StepView, rfc3339(0, 0), "ada", "s");
        e.step = Some(step);
        e.to_line() + "\n"
    }

    #[test]
    fn the_complete_prefix_stops_before_a_torn_or_invalid_last_line() {
        let (a, b) = (line(0), line(1));
        let ab = format!("{a}{b}");
        assert_eq!(complete_prefix(b""), 0);
        assert_eq!(complete_prefix(ab.as_bytes()), ab.len());
        assert_eq!(
            complete_prefix(format!("{a}{{\"v\":1,\"t").as_bytes()),
            a.len()
        );
        assert_eq!(
            complete_prefix(format!("{a}{{\"v\":1}}\n").as_bytes()),
            a.len()
        );
        assert_eq!(complete_prefix(format!("{a}\0\0\0").as_bytes()), a.len());
        // A bad line in the middle stays.
        let mid = format!("{a}junk\n{b}");
        assert_eq!(complete_prefix(mid.as_bytes()), mid.len());
        assert_eq!(complete_prefix(b"{\"v\""), 0);
    }

    #[test]
    fn a_crash_tail_is_plausible_and_another_file_is_not() {
        assert!(plausible_torn_line(b"{\"v\":1,"));
        assert!(plausible_torn_line(b"\0\0\0\0"));
        assert!(plausible_torn_line(b"\n"));
        assert!(!plausible_torn_line(b"\x89PNG\r\n"));
        assert!(!plausible_torn_line(b"name,score\n"));
    }

    #[test]
    fn log_file_names_keep_plain_ids_and_hash_the_rest() {
        assert_eq!(log_file_name("ada-17"), "log-ada-17.jsonl");
        let odd = log_file_name("a/b c");
        assert!(
            odd.starts_with("log-a_b_c-") && odd.ends_with(".jsonl"),
            "{odd}"
        );
        assert_ne!(log_file_name("a b"), log_file_name("a_b"));
        assert_ne!(log_file_name("a b"), log_file_name("a?b"));
        assert!(log_file_name("../../etc").starts_with("log-.._.._etc-"));
        assert!(log_file_name("").starts_with("log--"));
        assert!(log_file_name(&"x".repeat(200)).len() < 90);
    }

    #[test]
    fn the_sidecar_is_named_after_the_log_and_the_time() {
        let p = sidecar_path(Path::new("/h/log-ada.jsonl"), "2026-12-01T10:00:00.123Z");
        assert_eq!(
            p,
            PathBuf::from("/h/log-ada.jsonl.torn-2026-12-01T10-00-00.123Z")
        );
    }

    #[test]
    fn parsing_numbers_lines_and_calls_an_unterminated_last_line_torn() {
        let text = format!("{}junk\n{}{{\"v\"", line(0), line(1));
        let (events, bad) = parse_lines(text.as_bytes());
        assert_eq!(events.iter().map(|(n, _)| *n).collect::<Vec<_>>(), [1, 3]);
        assert_eq!(bad.len(), 2);
        assert_eq!(bad[0].line, 2);
        assert_eq!(bad[1].line, 4);
        assert!(bad[1].error.starts_with("torn"));
    }
}
