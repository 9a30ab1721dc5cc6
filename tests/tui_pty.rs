//! The built `shadelab tui` in a real pseudo-terminal: tmux runs it in a
//! detached pane (on a private server socket), the test types keys with
//! `send-keys` and reads the screen with `capture-pane`. It steps to a
//! question, answers it, quits, and then finds the answer in the log and
//! the terminal given back: the pane on its main screen again, the line
//! the script prints after the lab visible, and the tty in canonical mode
//! with echo. The same restore is checked after SIGTERM and Ctrl-C.
//!
//! Skipped (with a message) where tmux is not installed; `.ci/run`
//! installs it.

use shadelab::log::{AnswerValue, Event, EventKind, Grade};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// How long the pane may take to show what is waited for. Only a bound
/// that keeps a broken run from hanging: nothing is asserted about speed.
const PATIENCE: Duration = Duration::from_secs(90);

/// What the script prints once the lab has exited.
const AFTER: &str = "AFTER-THE-LAB";

const LESSON: &str = r#"(
    format_version: 1, id: "pty", title: "Lab in a pty", summary: "For the tmux test.",
    steps: [
        Text(title: "First words", paragraphs: ["Press the right arrow."]),
        Question(id: "pick", prompt: "Which is the second?", answer: Choices(
            choices: [
                (text: "one", explanation: "No: one is the first."),
                (text: "two", explanation: "Yes: two is the second."),
            ],
            key: ['B'])),
        Text(paragraphs: ["The end."]),
    ],
)"#;

/// A tmux server of this test's own, killed when dropped (also when the
/// test fails).
struct Tmux {
    socket: String,
}

impl Tmux {
    /// `None` if tmux cannot be run here.
    fn new(name: &str) -> Option<Self> {
        let found = Command::new("tmux").arg("-V").output();
        if !found.is_ok_and(|o| o.status.success()) {
            return None;
        }
        Some(Self {
            socket: format!("shadelab-{name}-{}", std::process::id()),
        })
    }

    fn run(&self, args: &[&str]) -> Output {
        Command::new("tmux")
            .args(["-L", &self.socket, "-f", "/dev/null"])
            .args(args)
            .output()
            .expect("tmux runs")
    }

    #[track_caller]
    fn ok(&self, args: &[&str]) -> String {
        let out = self.run(args);
        assert!(
            out.status.success(),
            "tmux {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn screen(&self) -> String {
        self.ok(&["capture-pane", "-p", "-t", "lab"])
    }

    fn alternate_on(&self) -> bool {
        self.ok(&["display-message", "-p", "-t", "lab", "#{alternate_on}"])
            .trim()
            == "1"
    }

    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "lab"];
        args.extend_from_slice(keys);
        self.ok(&args);
    }

    /// Waits until the screen satisfies `done`; fails with the screen if it
    /// does not within [`PATIENCE`].
    #[track_caller]
    fn wait_for(&self, what: &str, done: impl Fn(&Self, &str) -> bool) -> String {
        let start = Instant::now();
        loop {
            let screen = self.screen();
            if done(self, &screen) {
                return screen;
            }
            assert!(
                start.elapsed() < PATIENCE,
                "waited in vain for {what}; the pane shows:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits for the lab's screen (the alternate one) to show `text`.
    #[track_caller]
    fn wait_in_lab(&self, text: &str) -> String {
        self.wait_for(&format!("'{text}' in the lab"), |t, s| {
            s.contains(text) && t.alternate_on()
        })
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

/// `s` in single quotes for sh.
fn quoted(s: &Path) -> String {
    let s = s.display().to_string();
    assert!(!s.contains('\''), "a path without quotes: {s}");
    format!("'{s}'")
}

/// A session of the lab in a tmux pane, from a script that runs it, then
/// prints its exit code, the tty's modes and [`AFTER`], and waits.
struct Pane {
    tmux: Tmux,
    dir: tempfile::TempDir,
    log: PathBuf,
}

impl Pane {
    /// Starts `shadelab tui --student ada --log LOG` with `args`; `None`
    /// where tmux is missing.
    fn start(name: &str, args: &[&str]) -> Option<Self> {
        Self::start_with(name, "", args)
    }

    /// [`Self::start`] with `exports` (shell `NAME=value` words) in the
    /// lab's environment.
    fn start_with(name: &str, exports: &str, args: &[&str]) -> Option<Self> {
        let Some(tmux) = Tmux::new(name) else {
            eprintln!("SKIPPED: tmux is not installed, so the terminal lab is not run in a pty");
            return None;
        };
        let dir = tempfile::tempdir().expect("a temporary folder");
        let lessons = dir.path().join("lessons");
        std::fs::create_dir(&lessons).expect("a lessons folder");
        std::fs::write(lessons.join("01_pty.ron"), LESSON).expect("the lesson is written");
        let log = dir.path().join("ada.jsonl");
        let args: Vec<String> = args
            .iter()
            .map(|a| match *a {
                "LESSONS" => quoted(&lessons),
                a => a.to_string(),
            })
            .collect();
        let script = format!(
            "export HOME={home} XDG_CONFIG_HOME={home} XDG_DATA_HOME={home} COLORTERM=truecolor\n\
             export PIDFILE={pid} {exports}\n\
             sh -c 'echo $$ > \"$PIDFILE\"; exec \"$0\" \"$@\"' {bin} tui --student ada --log {log} {args}\n\
             echo \"EXIT=$?\"\n\
             stty -a | tr ' ;' '\\n\\n' | grep -x -e icanon -e -icanon -e echo -e -echo | tr '\\n' ' '\n\
             echo\n\
             echo {AFTER}\n\
             exec sleep 600\n",
            home = quoted(dir.path()),
            pid = quoted(&dir.path().join("pid")),
            bin = quoted(Path::new(env!("CARGO_BIN_EXE_shadelab"))),
            log = quoted(&log),
            args = args.join(" "),
        );
        let script_path = dir.path().join("run.sh");
        std::fs::write(&script_path, script).expect("the script is written");
        let command = format!("sh {}", quoted(&script_path));
        tmux.ok(&[
            "new-session",
            "-d",
            "-s",
            "lab",
            "-x",
            "100",
            "-y",
            "32",
            &command,
        ]);
        Some(Self { tmux, dir, log })
    }

    /// The lab's process id, once it has started.
    fn pid(&self) -> String {
        let path = self.dir.path().join("pid");
        // Complete once the line has its newline.
        let read = || std::fs::read_to_string(&path).unwrap_or_default();
        self.tmux
            .wait_for("the lab's process id", |_, _| read().ends_with('\n'));
        let pid = read().trim().to_string();
        assert!(
            !pid.is_empty() && pid.chars().all(|c| c.is_ascii_digit()),
            "a process id: '{pid}'"
        );
        pid
    }

    /// Waits for the script to go on after the lab, and checks that the
    /// terminal is back as it was. Returns the screen.
    #[track_caller]
    fn assert_restored(&self) -> String {
        let screen = self
            .tmux
            .wait_for("the lab to exit", |_, s| s.contains(AFTER));
        assert!(
            !self.tmux.alternate_on(),
            "the pane is back on its main screen:\n{screen}"
        );
        assert!(
            screen.contains("EXIT=0"),
            "the lab exited with 0:\n{screen}"
        );
        assert_canonical(&screen);
        assert!(
            !screen.contains("Shading Lab") && !screen.contains("Lessons"),
            "the lab's screen is gone from the main screen:\n{screen}"
        );
        screen
    }

    fn events(&self) -> Vec<Event> {
        let (events, bad) = shadelab::log::read_log(&self.log).expect("the log reads");
        assert!(bad.is_empty(), "every line of the log is an event: {bad:?}");
        events.into_iter().map(|(_, e)| e).collect()
    }
}

#[test]
fn a_student_steps_to_a_question_answers_it_and_quits() {
    let Some(p) = Pane::start(
        "answer",
        &["--lessons", "LESSONS", "--lesson", "pty", "--step", "0"],
    ) else {
        return;
    };
    let t = &p.tmux;
    t.wait_in_lab("First words");
    t.wait_in_lab("Student: ada");
    t.keys(&["Right"]);
    t.wait_in_lab("Which is the second?");
    t.keys(&["b"]);
    t.wait_in_lab("(●) B. two");
    t.keys(&["Enter"]);
    t.wait_in_lab("Right.");
    t.wait_in_lab("Yes: two is the second.");
    t.keys(&["q"]);
    p.assert_restored();

    let events = p.events();
    let answers: Vec<&Event> = events
        .iter()
        .filter(|e| e.event == EventKind::Answer)
        .collect();
    assert_eq!(answers.len(), 1, "{events:#?}");
    let a = answers[0];
    assert_eq!(a.student, "ada");
    assert_eq!(a.lesson.as_deref(), Some("pty"));
    assert_eq!(a.question.as_deref(), Some("pick"));
    assert_eq!(a.answer, Some(AnswerValue::Labels(vec!["B".into()])));
    assert_eq!(a.correct, Grade::Value(true));
    assert_eq!(
        events.last().map(|e| e.event),
        Some(EventKind::SessionEnd),
        "q ends the session in the log"
    );
}

#[test]
fn sigterm_ends_the_lab_and_restores_the_terminal() {
    // The built-in course, on a scene step: the picture is being drawn.
    let Some(p) = Pane::start("sigterm", &["--lesson", "diffuse", "--step", "3"]) else {
        return;
    };
    p.tmux.wait_in_lab("Student: ada");
    p.tmux.wait_in_lab("▀");
    let pid = p.pid();
    // The shell's own kill: no procps needed.
    let killed = Command::new("sh")
        .args(["-c", &format!("kill -TERM {pid}")])
        .status()
        .expect("sh runs");
    assert!(killed.success(), "SIGTERM was sent to {pid}");
    p.assert_restored();
    assert_eq!(
        p.events().last().map(|e| e.event),
        Some(EventKind::SessionEnd),
        "the session's end is logged"
    );
}

#[test]
fn ctrl_c_quits_and_restores_the_terminal() {
    let Some(p) = Pane::start(
        "ctrlc",
        &["--lessons", "LESSONS", "--lesson", "pty", "--step", "1"],
    ) else {
        return;
    };
    p.tmux.wait_in_lab("Which is the second?");
    p.tmux.keys(&["C-c"]);
    p.assert_restored();
    assert_eq!(
        p.events().last().map(|e| e.event),
        Some(EventKind::SessionEnd)
    );
}

/// An SSH connection that drops, a terminal window or tmux pane closed
/// under the lab: the lab notices, logs the session's end and exits (it
/// neither stays behind nor spins on the dead terminal).
#[test]
fn a_closed_terminal_ends_the_lab() {
    let Some(p) = Pane::start(
        "hangup",
        &["--lessons", "LESSONS", "--lesson", "pty", "--step", "1"],
    ) else {
        return;
    };
    p.tmux.wait_in_lab("Which is the second?");
    let pid = p.pid();
    p.tmux.ok(&["kill-server"]);
    // Running, or exited but not yet reaped (a zombie has ended).
    let alive = || {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"));
        match stat {
            Ok(s) => s
                .rsplit(')')
                .next()
                .is_some_and(|rest| !rest.trim_start().starts_with('Z')),
            Err(_) if Path::new("/proc/self").exists() => false,
            Err(_) => Command::new("sh")
                .args(["-c", &format!("kill -0 {pid} 2>/dev/null")])
                .status()
                .is_ok_and(|s| s.success()),
        }
    };
    let start = Instant::now();
    while alive() {
        if start.elapsed() > PATIENCE {
            // Not left behind spinning on the dead terminal.
            let _ = Command::new("sh")
                .args(["-c", &format!("kill -KILL {pid}")])
                .status();
            panic!("the lab (process {pid}) was still running after its terminal closed");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(
        p.events().last().map(|e| e.event),
        Some(EventKind::SessionEnd),
        "the session's end is logged"
    );
}

/// The shell's tty after the lab, as the script printed it: canonical
/// input and echo again, raw mode off.
fn assert_canonical(screen: &str) {
    let modes = screen
        .lines()
        .find(|l| l.contains("icanon"))
        .unwrap_or_else(|| panic!("the tty's modes are printed:\n{screen}"));
    let modes: Vec<&str> = modes.split_whitespace().collect();
    assert!(
        modes.contains(&"icanon") && modes.contains(&"echo"),
        "raw mode is off again (canonical input, echo): {modes:?}"
    );
}

/// A panic in the lab: the hook gives the terminal back before the panic
/// message is printed, so the message is readable on the main screen and
/// the shell's tty is canonical again.
#[test]
fn a_panic_restores_the_terminal_before_its_message() {
    let Some(p) = Pane::start_with(
        "panic",
        "SHADELAB_TUI_PANIC_FOR_TEST=1 RUST_BACKTRACE=0",
        &["--lessons", "LESSONS", "--lesson", "pty"],
    ) else {
        return;
    };
    let screen = p.tmux.wait_for("the lab to exit", |_, s| s.contains(AFTER));
    assert!(!p.tmux.alternate_on(), "the main screen again:\n{screen}");
    assert!(
        screen.contains("EXIT=101"),
        "a panic's exit code:\n{screen}"
    );
    assert!(
        screen.contains("SHADELAB_TUI_PANIC_FOR_TEST is set"),
        "the panic message is on the main screen:\n{screen}"
    );
    assert_canonical(&screen);
}
