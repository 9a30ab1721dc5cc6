//! The real terminal: raw mode and the alternate screen while the lab runs,
//! and the terminal given back as it was on every way out: quitting,
//! Ctrl-C (a key in raw mode), a panic (a hook restores the terminal before
//! the panic message is printed), SIGTERM, SIGHUP and SIGINT (a flag the
//! event loop reads at least every [`TICK`]), and a terminal that went away
//! (the session's end is logged then too).

use super::app::TuiApp;
use crossterm::event::{self, Event, KeyEventKind};
use crossterm::terminal::{
    EnterAlternateScreen, LeaveAlternateScreen, disable_raw_mode, enable_raw_mode,
};
use crossterm::{cursor, execute};
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;
use std::io::{self, IsTerminal, Stdout};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::Duration;

/// How often the loop looks at the signal flag when no key comes.
const TICK: Duration = Duration::from_millis(100);

/// Whether the terminal is in the lab's state (so restoring is needed).
static ACTIVE: AtomicBool = AtomicBool::new(false);

/// Puts the terminal back: raw mode off, the main screen, the cursor shown.
/// Does nothing if the lab did not change it (or restored it already).
pub fn restore() {
    if ACTIVE.swap(false, Ordering::SeqCst) {
        let _ = disable_raw_mode();
        let _ = execute!(io::stdout(), LeaveAlternateScreen, cursor::Show);
    }
}

/// The terminal in the lab's state for as long as it lives.
pub struct Guard(());

impl Guard {
    /// Raw mode, the alternate screen, the cursor hidden; a panic hook that
    /// restores the terminal first, then runs the previous hook.
    pub fn enter() -> io::Result<Self> {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            restore();
            previous(info);
        }));
        ACTIVE.store(true, Ordering::SeqCst);
        let guard = Self(());
        enable_raw_mode()?;
        execute!(io::stdout(), EnterAlternateScreen, cursor::Hide)?;
        Ok(guard)
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        restore();
    }
}

/// Registers SIGTERM, SIGHUP and SIGINT to set the returned flag.
pub fn stop_flag() -> io::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGHUP,
        signal_hook::consts::SIGINT,
    ] {
        signal_hook::flag::register(sig, Arc::clone(&flag))?;
    }
    Ok(flag)
}

/// Runs `app` in the terminal until it asks to exit or `stop` is set.
pub fn run(app: &mut TuiApp, stop: &AtomicBool) -> io::Result<()> {
    let _guard = Guard::enter()?;
    let mut terminal = Terminal::new(CrosstermBackend::new(io::stdout()))?;
    event_loop(&mut terminal, app, stop)
}

fn event_loop(
    terminal: &mut Terminal<CrosstermBackend<Stdout>>,
    app: &mut TuiApp,
    stop: &AtomicBool,
) -> io::Result<()> {
    let events = read_events();
    let mut dirty = true;
    loop {
        // A closed terminal (SSH dropped, the window or tmux pane closed)
        // is noticed here even if no SIGHUP comes.
        if stop.load(Ordering::SeqCst) || !io::stdin().is_terminal() {
            app.terminate();
            return Ok(());
        }
        if dirty {
            if let Err(e) = terminal.draw(|f| super::view::draw(app, f)) {
                app.terminate();
                return Err(e);
            }
            dirty = false;
            // Fault injection for the test that a panic gives the terminal
            // back (tests/tui_pty.rs): there is no other way to make the
            // lab panic on purpose.
            if std::env::var_os("SHADELAB_TUI_PANIC_FOR_TEST").is_some() {
                panic!("SHADELAB_TUI_PANIC_FOR_TEST is set");
            }
        }
        if app.exit_requested() {
            return Ok(());
        }
        let mut next = events.recv_timeout(TICK);
        // Everything queued is handled before the next (slower) draw.
        loop {
            match next {
                Ok(Ok(Event::Key(k))) if k.kind != KeyEventKind::Release => {
                    app.key(k);
                    dirty = true;
                }
                Ok(Ok(Event::Resize(..) | Event::FocusGained)) => dirty = true,
                Ok(Ok(_)) | Err(RecvTimeoutError::Timeout) => {}
                Ok(Err(e)) => {
                    app.terminate();
                    return Err(e);
                }
                Err(RecvTimeoutError::Disconnected) => {
                    app.terminate();
                    return Err(io::Error::other("the terminal's input ended"));
                }
            }
            if app.exit_requested() {
                break;
            }
            match events.try_recv() {
                Ok(e) => next = Ok(e),
                Err(_) => break,
            }
        }
    }
}

/// The terminal's events, read on a thread of their own. crossterm's
/// `event::poll` never returns once the terminal is gone (its read loop
/// retries a dead tty forever, crossterm issue #793), so the loop must not
/// wait in it: it waits on this channel instead, where it can still see
/// the stop flag. A reader stuck that way ends with the process.
fn read_events() -> Receiver<io::Result<Event>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        loop {
            let e = event::read();
            let failed = e.is_err();
            if tx.send(e).is_err() || failed {
                return;
            }
        }
    });
    rx
}
