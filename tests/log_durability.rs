//! The participation log's durability: an acknowledged record is never
//! lost (the guarantees are in `src/log/writer.rs` and `docs/LOG.md`).
//!
//! One binary, one module per claim. The SIGKILL test re-runs this binary
//! as its own child (`sigkill::child_writer`, which does nothing unless
//! `SHADELAB_LOG_CHILD` is set).

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use shadelab::log::{
    Event, EventKind, FileSink, LogError, LogWriter, Sink, Status, open_log, read_log, rfc3339,
};

/// A step-view event whose `session` and `step` say who wrote it and when.
fn event(student: &str, session: &str, step: usize) -> Event {
    let mut e = Event::new(
        EventKind::StepView,
        rfc3339(1_796_119_200, (step % 1000) as u32),
        student,
        session,
    );
    e.lesson = Some("diffuse".into());
    e.step = Some(step);
    e
}

/// The (session, step) of every event in the log, in order; panics on bad
/// lines.
fn steps_in(path: &Path) -> Vec<(String, usize)> {
    let (events, bad) = read_log(path).expect("log readable");
    assert!(bad.is_empty(), "bad lines in {}: {bad:?}", path.display());
    events
        .into_iter()
        .map(|(_, e)| (e.session, e.step.unwrap_or(usize::MAX)))
        .collect()
}

/// splitmix64: a seeded, printed randomness for the tests that need one.
struct Rng(u64);

impl Rng {
    fn from_env_or_clock(name: &str) -> Self {
        let seed = std::env::var("SHADELAB_TEST_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| {
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(1, |d| d.as_nanos() as u64)
            });
        println!("{name}: seed {seed} (rerun with SHADELAB_TEST_SEED={seed})");
        Self(seed)
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `lo..hi`.
    fn range(&mut self, lo: u64, hi: u64) -> u64 {
        lo + self.next() % (hi - lo)
    }
}

/// The injected writer: a test double of the file that records the order of
/// writes, syncs and (pushed by the test) acknowledgements.
mod order {
    use super::*;

    #[derive(Debug, Clone, PartialEq)]
    pub enum Op {
        Write(Vec<u8>),
        WriteFailed,
        Sync,
        SyncFailed,
        Ack(u64),
    }

    pub struct Recorder {
        pub ops: Arc<Mutex<Vec<Op>>>,
        /// Which append calls (0-based) fail.
        pub fail_writes: Vec<usize>,
        /// Which sync calls (0-based) fail.
        pub fail_syncs: Vec<usize>,
        writes: usize,
        syncs: usize,
    }

    impl Recorder {
        pub fn new(fail_writes: Vec<usize>, fail_syncs: Vec<usize>) -> Self {
            Self {
                ops: Arc::default(),
                fail_writes,
                fail_syncs,
                writes: 0,
                syncs: 0,
            }
        }
    }

    impl Sink for Recorder {
        fn append(&mut self, buf: &[u8]) -> io::Result<()> {
            let n = self.writes;
            self.writes += 1;
            let mut ops = self.ops.lock().expect("ops");
            if self.fail_writes.contains(&n) {
                ops.push(Op::WriteFailed);
                return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full"));
            }
            ops.push(Op::Write(buf.to_vec()));
            Ok(())
        }

        fn sync(&mut self) -> io::Result<()> {
            let n = self.syncs;
            self.syncs += 1;
            let mut ops = self.ops.lock().expect("ops");
            if self.fail_syncs.contains(&n) {
                ops.push(Op::SyncFailed);
                return Err(io::Error::other("I/O error"));
            }
            ops.push(Op::Sync);
            Ok(())
        }

        fn location(&self) -> &Path {
            Path::new("recorder.jsonl")
        }
    }

    fn line(e: &Event) -> Vec<u8> {
        format!("{}\n", e.to_line()).into_bytes()
    }

    #[test]
    fn each_ack_follows_the_sync_of_one_whole_line_write() {
        let sink = Recorder::new(vec![], vec![]);
        let ops = Arc::clone(&sink.ops);
        let mut w = LogWriter::new(sink);
        let events: Vec<Event> = (0..20).map(|i| event("ada", "s", i)).collect();
        for e in &events {
            let ack = w.record(e).expect("no failure injected");
            ops.lock().expect("ops").push(Op::Ack(ack.seq));
        }
        let expected: Vec<Op> = events
            .iter()
            .enumerate()
            .flat_map(|(i, e)| [Op::Write(line(e)), Op::Sync, Op::Ack(i as u64)])
            .collect();
        assert_eq!(*ops.lock().expect("ops"), expected);
    }

    #[test]
    fn with_failing_writes_and_syncs_no_ack_precedes_its_sync() {
        // Writes 2 and 6 fail (disk full); syncs 4 and 5 fail (I/O error).
        let sink = Recorder::new(vec![2, 6], vec![4, 5]);
        let ops = Arc::clone(&sink.ops);
        let mut w = LogWriter::new(sink);
        let events: Vec<Event> = (0..12).map(|i| event("ada", "s", i)).collect();
        for e in &events {
            match w.record(e) {
                Ok(ack) => {
                    let first = ack.seq - ack.also_saved as u64;
                    let mut o = ops.lock().expect("ops");
                    o.extend((first..=ack.seq).map(Op::Ack));
                }
                Err(err) => {
                    assert!(matches!(err, LogError::NotSaved { .. }), "{err}");
                    assert!(err.to_string().contains("recorder.jsonl"), "{err}");
                    assert!(w.has_unsaved());
                }
            }
        }
        let held: Vec<u64> = w.unsaved_seqs().collect();
        if let Ok(n) = w.retry() {
            assert_eq!(n, held.len());
            ops.lock()
                .expect("ops")
                .extend(held.into_iter().map(Op::Ack));
        }
        assert_eq!(w.pending(), 0, "everything saved after the retry");

        // Replay: a line is durable once a successful sync follows its write;
        // every ack must name a durable line, and come right after a sync.
        let ops = ops.lock().expect("ops").clone();
        let mut written: Vec<Vec<u8>> = Vec::new();
        let mut durable: Vec<Vec<u8>> = Vec::new();
        let mut acked = Vec::new();
        for (i, op) in ops.iter().enumerate() {
            match op {
                Op::Write(b) => {
                    assert_eq!(b.iter().filter(|&&c| c == b'\n').count(), 1);
                    assert!(b.ends_with(b"\n"), "one write holds one whole line");
                    written.push(b.clone());
                }
                Op::Sync => durable.append(&mut written),
                Op::WriteFailed | Op::SyncFailed => {}
                Op::Ack(seq) => {
                    let l = line(&events[*seq as usize]);
                    assert!(durable.contains(&l), "ack {seq} at op {i} before its sync");
                    assert!(
                        ops[..i]
                            .iter()
                            .rev()
                            .find(|o| !matches!(o, Op::Ack(_)))
                            .is_some_and(|o| *o == Op::Sync),
                        "ack {seq} at op {i} does not follow a sync: {ops:?}"
                    );
                    acked.push(*seq);
                }
            }
        }
        acked.sort_unstable();
        assert_eq!(
            acked,
            (0..12).collect::<Vec<_>>(),
            "every record acked once"
        );
        // The first occurrence of each line is in record order (a retried
        // line may appear twice after a failed sync; never out of order).
        let mut firsts: Vec<usize> = Vec::new();
        for b in &durable {
            let step = Event::from_line(std::str::from_utf8(b).expect("utf8").trim_end())
                .expect("parses")
                .step
                .expect("step");
            if !firsts.contains(&step) {
                firsts.push(step);
            }
        }
        assert_eq!(firsts, (0..12).collect::<Vec<_>>());
    }
}

/// A child process writing in a loop is killed with SIGKILL at 50 random
/// moments; every event it reported as saved is in the log afterwards.
mod sigkill {
    use super::*;
    use std::io::BufRead;
    use std::process::{Child, Command, Stdio};
    use std::sync::mpsc;
    use std::time::{Duration, Instant};

    const CHILD_ENV: &str = "SHADELAB_LOG_CHILD";
    const RUN_ENV: &str = "SHADELAB_LOG_RUN";
    const MARK: &str = "@@child: ";

    /// The child's report in a stdout line, if there is one.
    fn report(line: &str) -> Option<&str> {
        line.find(MARK).map(|i| &line[i + MARK.len()..])
    }

    /// Runs only as the child: opens the log, reports a recovery, then
    /// records events in a loop, printing `ACK <run> <i>` after each
    /// acknowledgement. Bounded in time in case the parent is gone.
    #[test]
    fn child_writer() {
        let Ok(path) = std::env::var(CHILD_ENV) else {
            return;
        };
        let run = std::env::var(RUN_ENV).unwrap_or_default();
        let mut out = io::stdout().lock();
        let say = |out: &mut io::StdoutLock<'_>, s: String| {
            // After a marker: the harness may have started the line.
            let _ = writeln!(out, "{MARK}{s}");
            let _ = out.flush();
        };
        let (mut w, recovery) = match open_log(Path::new(&path), "kid") {
            Ok(x) => x,
            Err(e) => return say(&mut out, format!("ERR {e}")),
        };
        if let Some(t) = &recovery.torn {
            say(&mut out, format!("TORN {}", t.byte_len()));
        }
        if *w.status() != Status::Saved {
            return say(&mut out, format!("ERR {}", w.status()));
        }
        say(&mut out, "OPEN".into());
        let start = Instant::now();
        let session = format!("run{run}");
        for i in 0.. {
            if start.elapsed() > Duration::from_secs(20) {
                break;
            }
            match w.record(&event("kid", &session, i)) {
                Ok(_) => say(&mut out, format!("ACK {run} {i}")),
                Err(e) => return say(&mut out, format!("ERR {e}")),
            }
        }
    }

    /// The child, and a channel of its stdout lines.
    fn spawn_child(log: &Path, run: usize) -> (Child, mpsc::Receiver<String>) {
        let exe = std::env::current_exe().expect("test executable");
        let mut child = Command::new(exe)
            .args([
                "sigkill::child_writer",
                "--exact",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(CHILD_ENV, log)
            .env(RUN_ENV, run.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn child");
        let stdout = child.stdout.take().expect("piped stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in io::BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        (child, rx)
    }

    #[test]
    fn every_acknowledged_event_survives_50_sigkills() {
        let started = Instant::now();
        let mut rng = Rng::from_env_or_clock("sigkill");
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-kid.jsonl");
        let mut acked: Vec<Vec<usize>> = Vec::new();
        // Power cuts simulated between runs: a random prefix of a line
        // appended by hand, which the next open must move aside.
        let mut injected: Vec<Vec<u8>> = Vec::new();
        let mut outstanding: Option<usize> = None;
        let (mut torn_reports, mut unexplained_torn) = (0, 0);
        for run in 0..50 {
            let log_bytes = fs::read(&log).unwrap_or_default();
            if outstanding.is_some() && log_bytes.last().is_none_or(|&b| b == b'\n') {
                // Moved aside by a child killed before it could say so.
                outstanding = None;
            }
            if outstanding.is_none() && rng.range(0, 4) == 0 {
                let whole = event("kid", "powercut", run).to_line();
                let cut = rng.range(1, whole.len() as u64) as usize;
                let tail = whole.as_bytes()[..cut].to_vec();
                OpenOptions::new()
                    .append(true)
                    .create(true)
                    .open(&log)
                    .and_then(|mut f| f.write_all(&tail))
                    .expect("inject a torn line");
                outstanding = Some(tail.len());
                injected.push(tail);
            }
            let (mut child, rx) = spawn_child(&log, run);
            std::thread::sleep(Duration::from_millis(rng.range(5, 300)));
            child.kill().expect("SIGKILL");
            let _ = child.wait();
            let mut mine = Vec::new();
            for line in rx.iter() {
                let Some(said) = report(&line) else { continue };
                let words: Vec<&str> = said.split(' ').collect();
                match words.as_slice() {
                    ["ACK", r, i] => {
                        assert_eq!(*r, run.to_string());
                        mine.push(i.parse::<usize>().expect("seq"));
                    }
                    ["TORN", n] => {
                        torn_reports += 1;
                        let n: usize = n.parse().expect("len");
                        match outstanding.take() {
                            Some(len) => assert_eq!(n, len, "run {run}: the injected tail"),
                            None => unexplained_torn += 1,
                        }
                    }
                    ["ERR", ..] => panic!("run {run}: child failed: {line}"),
                    _ => {}
                }
            }
            acked.push(mine);
        }
        // The lab's next start recovers whatever the last kill left.
        let (w, last) = open_log(&log, "kid").expect("reopen");
        drop(w);
        if last.torn.is_some() {
            torn_reports += 1;
            if outstanding.is_none() {
                unexplained_torn += 1;
            }
        }

        let in_log = steps_in(&log);
        for (run, mine) in acked.iter().enumerate() {
            let session = format!("run{run}");
            let steps: Vec<usize> = in_log
                .iter()
                .filter(|(s, _)| *s == session)
                .map(|(_, i)| *i)
                .collect();
            assert_eq!(
                steps,
                (0..steps.len()).collect::<Vec<_>>(),
                "run {run}: lines in order, none lost or doubled"
            );
            assert_eq!(*mine, (0..mine.len()).collect::<Vec<_>>());
            // Killed after the write and before the report: one more.
            assert!(
                steps.len() == mine.len() || steps.len() == mine.len() + 1,
                "run {run}: {} acknowledged, {} in the log",
                mine.len(),
                steps.len()
            );
        }
        assert!(in_log.iter().all(|(s, _)| s != "powercut"));
        let mut sidecars = Vec::new();
        for entry in fs::read_dir(dir.path()).expect("dir") {
            let p = entry.expect("entry").path();
            let name = p
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .to_string();
            if name.starts_with("log-kid.jsonl.torn-") {
                sidecars.extend(fs::read(&p).expect("sidecar"));
            }
        }
        for tail in &injected {
            let mut want = tail.clone();
            want.push(b'\n');
            assert!(
                sidecars.windows(want.len()).any(|w| w == want.as_slice()),
                "an injected torn line is not in a sidecar: {}",
                String::from_utf8_lossy(tail)
            );
        }
        // A kill never tears a line by itself (one write each); at most one
        // torn line per kill in any case.
        assert!(unexplained_torn <= 50);
        let total: usize = acked.iter().map(Vec::len).sum();
        println!(
            "sigkill: 50 kills, {total} acknowledged events all present, {} torn lines injected, \
             {torn_reports} recoveries reported ({unexplained_torn} from kills alone), {:.1} s",
            injected.len(),
            started.elapsed().as_secs_f64()
        );
        assert!(total > 0, "the children never got to write");
    }

    #[test]
    fn a_second_lab_on_the_same_log_is_refused_by_name() {
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-kid.jsonl");
        let (mut child, rx) = spawn_child(&log, 0);
        // Wait until the child holds the lock and has written.
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let line = rx
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
                .expect("child reports");
            let said = report(&line).unwrap_or_default();
            assert!(!said.starts_with("ERR"), "{line}");
            if said.starts_with("ACK") {
                break;
            }
        }
        let second = open_log(&log, "kid");
        let _ = child.kill();
        let _ = child.wait();
        match second {
            Err(e @ LogError::Locked { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(&log.display().to_string()), "{msg}");
                assert!(msg.contains("another running Shading Lab"), "{msg}");
            }
            Err(e) => panic!("expected Locked, got {e}"),
            Ok(_) => panic!("a second lab opened a locked log"),
        }
        // The lock dies with the process.
        assert!(open_log(&log, "kid").is_ok());
    }
}

/// A fixture log whose last line was cut off by a crash.
mod torn_fixture {
    use super::*;

    const FIXTURE: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/logs/torn.jsonl"
    );

    fn sidecars(dir: &Path) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = fs::read_dir(dir)
            .expect("dir")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.to_string_lossy().contains(".torn-"))
            .collect();
        v.sort();
        v
    }

    #[test]
    fn the_torn_last_line_is_moved_aside_reported_and_not_in_the_way() {
        let original = fs::read(FIXTURE).expect("fixture");
        assert_ne!(original.last(), Some(&b'\n'), "the fixture ends torn");
        let cut = original.iter().rposition(|&b| b == b'\n').expect("lines") + 1;
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-ada.jsonl");
        fs::copy(FIXTURE, &log).expect("copy");

        let (mut w, rec) = open_log(&log, "ada").expect("open");
        let torn = rec.torn.clone().expect("torn line reported");
        assert_eq!(torn.bytes, original[cut..]);
        assert_eq!(torn.byte_len(), (original.len() - cut) as u64);
        assert_eq!(torn.offset, cut as u64);
        assert_eq!(torn.line, 4);
        assert!(torn.text().ends_with("\"question\":\"albe"));
        assert_eq!((rec.events, rec.bad_lines), (3, 0));
        assert!(rec.other_students.is_empty());
        let notice = rec.notices().join("\n");
        assert!(
            notice.contains(&torn.sidecar.display().to_string())
                && notice.contains(&format!("{} byte(s)", torn.byte_len())),
            "{notice}"
        );
        assert_eq!(sidecars(dir.path()), std::slice::from_ref(&torn.sidecar));
        assert!(
            torn.sidecar
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("log-ada.jsonl.torn-"))
        );
        // Nothing dropped: the log plus the sidecar (less its separator
        // newline) is the original, byte for byte.
        let kept = fs::read(&log).expect("log");
        let moved = fs::read(&torn.sidecar).expect("sidecar");
        assert_eq!(kept, original[..cut]);
        assert_eq!(moved, [&original[cut..], b"\n"].concat());

        // What follows is not corrupted by what was torn.
        assert!(w.record(&event("ada", "s2", 0)).is_ok());
        drop(w);
        let (events, bad) = read_log(&log).expect("read");
        assert!(bad.is_empty(), "{bad:?}");
        assert_eq!(
            events.iter().map(|(n, _)| *n).collect::<Vec<_>>(),
            [1, 2, 3, 4]
        );
        assert_eq!(events[3].1.session, "s2");
        // A clean log recovers nothing.
        let (_w, again) = open_log(&log, "ada").expect("reopen");
        assert_eq!(again.torn, None);
        assert_eq!(sidecars(dir.path()).len(), 1);
    }

    #[test]
    fn a_complete_but_invalid_last_line_is_moved_and_a_bad_middle_line_stays() {
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-ada.jsonl");
        let good = |i| event("ada", "s", i).to_line() + "\n";
        let text = format!("{}not json\n{}{{\"v\":1}}\n", good(0), good(1));
        fs::write(&log, &text).expect("write");
        let (_w, rec) = open_log(&log, "ada").expect("open");
        assert_eq!(
            rec.torn.as_ref().map(|t| t.bytes.clone()),
            Some(b"{\"v\":1}\n".to_vec())
        );
        assert_eq!((rec.events, rec.bad_lines), (2, 1));
        let (events, bad) = read_log(&log).expect("read");
        assert_eq!(events.len(), 2);
        assert_eq!(
            (bad.len(), bad[0].line, bad[0].text.as_str()),
            (1, 2, "not json")
        );
    }

    #[test]
    fn a_file_that_is_not_a_log_is_refused_and_untouched() {
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("picture.png");
        let bytes = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR".to_vec();
        fs::write(&log, &bytes).expect("write");
        match open_log(&log, "ada") {
            Err(e @ LogError::NotALog { .. }) => {
                assert!(e.to_string().contains("picture.png"), "{e}");
            }
            Err(e) => panic!("expected NotALog, got {e}"),
            Ok(_) => panic!("opened a PNG as a log"),
        }
        assert_eq!(fs::read(&log).expect("read"), bytes);
        assert!(sidecars(dir.path()).is_empty());
    }

    #[test]
    fn other_students_in_the_log_are_reported() {
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-ada.jsonl");
        fs::write(&log, event("bob", "s", 0).to_line() + "\n").expect("write");
        let (_w, rec) = open_log(&log, "ada").expect("open");
        assert_eq!(rec.other_students, ["bob"]);
        assert!(rec.notices().iter().any(|n| n.contains("bob")));
    }
}

/// Two writers at once.
mod two_writers {
    use super::*;

    #[test]
    fn a_second_file_sink_on_one_log_fails_cleanly() {
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-ada.jsonl");
        let (first, _) = FileSink::open(&log, "ada").expect("first");
        match FileSink::open(&log, "ada") {
            Err(e @ LogError::Locked { .. }) => {
                assert!(e.to_string().contains(&log.display().to_string()), "{e}");
            }
            other => panic!("expected Locked, got {other:?}"),
        }
        drop(first);
        assert!(
            FileSink::open(&log, "ada").is_ok(),
            "free again once closed"
        );
    }

    /// Two `record` loops through one writer behind a mutex.
    #[test]
    fn a_shared_writer_never_interleaves_lines() {
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-ada.jsonl");
        let (w, _) = open_log(&log, "ada").expect("open");
        let w = Arc::new(Mutex::new(w));
        let threads: Vec<_> = ["a", "b"]
            .into_iter()
            .map(|name| {
                let w = Arc::clone(&w);
                std::thread::spawn(move || {
                    for i in 0..150 {
                        let e = event("ada", name, i);
                        let ack = w.lock().expect("writer").record(&e);
                        assert!(ack.is_ok(), "{ack:?}");
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().expect("thread");
        }
        check_two_streams(&log, 150);
    }

    /// The lock deliberately bypassed (as on a network home directory
    /// without locks): two writers with their own unlocked file handles,
    /// each line still one append, so lines never interleave (on a local
    /// file system).
    #[test]
    fn unlocked_writers_on_one_file_never_interleave_lines() {
        struct Unlocked(fs::File, PathBuf);
        impl Sink for Unlocked {
            fn append(&mut self, buf: &[u8]) -> io::Result<()> {
                let n = self.0.write(buf)?;
                assert_eq!(n, buf.len());
                Ok(())
            }
            fn sync(&mut self) -> io::Result<()> {
                self.0.sync_data()
            }
            fn location(&self) -> &Path {
                &self.1
            }
        }
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-ada.jsonl");
        let threads: Vec<_> = ["a", "b"]
            .into_iter()
            .map(|name| {
                let f = OpenOptions::new()
                    .append(true)
                    .create(true)
                    .open(&log)
                    .expect("open");
                let mut w = LogWriter::new(Unlocked(f, log.clone()));
                std::thread::spawn(move || {
                    for i in 0..150 {
                        // Long lines, to give interleaving every chance.
                        let mut e = event("ada", name, i);
                        e.question = Some(name.repeat(2000));
                        assert!(w.record(&e).is_ok());
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().expect("thread");
        }
        check_two_streams(&log, 150);
    }

    fn check_two_streams(log: &Path, n: usize) {
        let lines = steps_in(log);
        assert_eq!(lines.len(), 2 * n);
        for name in ["a", "b"] {
            let mine: Vec<usize> = lines
                .iter()
                .filter(|(s, _)| s == name)
                .map(|(_, i)| *i)
                .collect();
            assert_eq!(mine, (0..n).collect::<Vec<_>>(), "stream {name}");
        }
    }
}

/// A log that cannot be written gives a visible error and loses nothing.
mod unwritable {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Makes `path` unwritable even for root where it can: chmod 0444, and
    /// where that does not stop the current user, `chattr +i`. Undone on
    /// drop.
    #[cfg(unix)]
    struct ReadOnly {
        path: PathBuf,
        immutable: bool,
    }

    #[cfg(unix)]
    impl ReadOnly {
        fn make(path: &Path) -> Option<Self> {
            use std::os::unix::fs::PermissionsExt;
            let writable = || OpenOptions::new().append(true).open(path).is_ok();
            fs::set_permissions(path, fs::Permissions::from_mode(0o444)).ok()?;
            let mut guard = Self {
                path: path.to_path_buf(),
                immutable: false,
            };
            if !writable() {
                return Some(guard);
            }
            // Root ignores the mode; the immutable attribute stops root too.
            guard.immutable = std::process::Command::new("chattr")
                .arg("+i")
                .arg(path)
                .stderr(std::process::Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            (!writable()).then_some(guard)
        }
    }

    #[cfg(unix)]
    impl Drop for ReadOnly {
        fn drop(&mut self) {
            use std::os::unix::fs::PermissionsExt;
            if self.immutable {
                let _ = std::process::Command::new("chattr")
                    .arg("-i")
                    .arg(&self.path)
                    .status();
            }
            let _ = fs::set_permissions(&self.path, fs::Permissions::from_mode(0o644));
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_read_only_log_holds_answers_and_saves_them_when_writable_again() {
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-ada.jsonl");
        let (mut w, _) = open_log(&log, "ada").expect("open");
        assert!(w.record(&event("ada", "s", 0)).is_ok());
        drop(w);

        let Some(read_only) = ReadOnly::make(&log) else {
            println!(
                "read-only: neither chmod 0444 nor chattr +i stops this user here; \
                 the same path is covered by the failing injected sink below"
            );
            return;
        };
        println!(
            "read-only: made unwritable by {}",
            if read_only.immutable {
                "chattr +i (running as root)"
            } else {
                "chmod 0444"
            }
        );
        let (mut w, _) = open_log(&log, "ada").expect("a writer even when read-only");
        let shown = w.status().to_string();
        assert!(
            shown.starts_with("NOT SAVED") && shown.contains(&log.display().to_string()),
            "{shown}"
        );
        for step in [1, 2] {
            let err = w.record(&event("ada", "s", step)).expect_err("read-only");
            let msg = err.to_string();
            assert!(msg.contains(&log.display().to_string()), "{msg}");
            assert!(
                msg.contains("denied") || msg.contains("not permitted"),
                "the reason is shown: {msg}"
            );
            assert_eq!(w.pending(), step);
        }
        assert!(w.has_unsaved());
        assert!(
            w.quit_warning()
                .is_some_and(|q| q.contains("2 answer record(s) are not saved")),
            "{:?}",
            w.quit_warning()
        );
        // Nothing was written meanwhile.
        assert_eq!(steps_in(&log), [("s".to_string(), 0)]);

        drop(read_only);
        assert_eq!(w.retry().expect("writable again"), 2);
        assert_eq!(*w.status(), Status::Saved);
        assert!(!w.has_unsaved() && w.quit_warning().is_none());
        assert!(w.record(&event("ada", "s", 3)).is_ok());
        drop(w);
        let steps: Vec<usize> = steps_in(&log).into_iter().map(|(_, i)| i).collect();
        assert_eq!(steps, [0, 1, 2, 3]);
    }

    /// A disk that holds `capacity` bytes, shared with the test.
    struct SmallDisk {
        data: Arc<Mutex<Vec<u8>>>,
        capacity: Arc<AtomicUsize>,
    }

    impl Sink for SmallDisk {
        fn append(&mut self, buf: &[u8]) -> io::Result<()> {
            let mut data = self.data.lock().expect("data");
            if data.len() + buf.len() > self.capacity.load(Ordering::SeqCst) {
                return Err(io::Error::new(
                    io::ErrorKind::StorageFull,
                    "No space left on device",
                ));
            }
            data.extend_from_slice(buf);
            Ok(())
        }
        fn sync(&mut self) -> io::Result<()> {
            Ok(())
        }
        fn location(&self) -> &Path {
            Path::new("/full/log-ada.jsonl")
        }
    }

    #[test]
    fn a_full_disk_holds_answers_in_order_until_there_is_room() {
        let data = Arc::new(Mutex::new(Vec::new()));
        let line_len = event("ada", "s", 0).to_line().len() + 1;
        let capacity = Arc::new(AtomicUsize::new(2 * line_len));
        let mut w = LogWriter::new(SmallDisk {
            data: Arc::clone(&data),
            capacity: Arc::clone(&capacity),
        });
        assert!(w.record(&event("ada", "s", 0)).is_ok());
        assert!(w.record(&event("ada", "s", 1)).is_ok());
        for step in [2, 3, 4] {
            let msg = w
                .record(&event("ada", "s", step))
                .expect_err("full")
                .to_string();
            assert!(
                msg.contains("/full/log-ada.jsonl") && msg.contains("No space left"),
                "{msg}"
            );
        }
        assert_eq!(w.pending(), 3);
        assert!(w.status().to_string().contains("No space left"));
        assert!(w.quit_warning().is_some());
        // Still full: the retry fails and keeps everything.
        assert!(w.retry().is_err());
        assert_eq!(w.pending(), 3);
        capacity.store(usize::MAX, Ordering::SeqCst);
        let ack = w.record(&event("ada", "s", 5)).expect("room again");
        assert_eq!((ack.seq, ack.also_saved), (5, 3));
        assert_eq!(*w.status(), Status::Saved);
        let text = String::from_utf8(data.lock().expect("data").clone()).expect("utf8");
        let steps: Vec<usize> = text
            .lines()
            .map(|l| Event::from_line(l).expect("parses").step.expect("step"))
            .collect();
        assert_eq!(steps, [0, 1, 2, 3, 4, 5]);
    }

    /// The kernel's own "disk full": /dev/full fails every write with
    /// ENOSPC, and the error reaches the student.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_real_enospc_is_shown_and_the_answer_held() {
        let (sink, _) = FileSink::open(Path::new("/dev/full"), "ada").expect("open /dev/full");
        let mut w = LogWriter::new(sink);
        let msg = w
            .record(&event("ada", "s", 0))
            .expect_err("ENOSPC")
            .to_string();
        assert!(
            msg.contains("/dev/full") && msg.contains("No space left on device"),
            "{msg}"
        );
        assert_eq!(w.pending(), 1);
        assert!(w.retry().is_err());
        assert_eq!(w.unsaved_lines().count(), 1);
    }
}

/// `shadelab export --out FILE`.
mod export {
    use super::*;
    use shadelab::log::{default_log_path, export};

    #[test]
    fn export_copies_exactly_and_refuses_to_overwrite_unless_asked() {
        let dir = tempfile::tempdir().expect("tempdir");
        let log = dir.path().join("log-ada.jsonl");
        let (mut w, _) = open_log(&log, "ada").expect("open");
        for i in 0..3 {
            assert!(w.record(&event("ada", "s", i)).is_ok());
        }
        let out = dir.path().join("hand-in.jsonl");
        let report = export(&log, &out, false).expect("export");
        assert_eq!((report.events, report.bad_lines), (3, 0));
        assert_eq!(fs::read(&out).expect("out"), fs::read(&log).expect("log"));
        match export(&log, &out, false) {
            Err(e @ LogError::ExportExists { .. }) => {
                assert!(e.to_string().contains("hand-in.jsonl"), "{e}");
            }
            other => panic!("expected ExportExists, got {other:?}"),
        }
        assert!(w.record(&event("ada", "s", 3)).is_ok());
        assert_eq!(export(&log, &out, true).expect("overwrite").events, 4);
        assert_eq!(fs::read(&out).expect("out"), fs::read(&log).expect("log"));
    }

    #[test]
    fn the_default_log_is_named_after_the_student() {
        if let Some(p) = default_log_path("ada") {
            assert_eq!(
                p.file_name().and_then(|n| n.to_str()),
                Some("log-ada.jsonl")
            );
            assert!(
                p.components().any(|c| c.as_os_str() == "shadelab"),
                "{}",
                p.display()
            );
        }
    }
}
