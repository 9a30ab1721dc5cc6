//! The terminal lab, `shadelab tui`: the course window's lab in a terminal,
//! for students on SSH or without a desktop. The same [`CourseLab`] state,
//! grading and log as the window; this module only maps keys to
//! [`LabAction`]s ([`keys`]) and draws the state ([`draw`]), pictures as
//! half-block cells ([`picture`]).
//!
//! [`CourseLab`]: crate::app::CourseLab
//! [`LabAction`]: crate::app::LabAction

mod app;
pub mod keys;
pub mod picture;
mod terminal;
mod view;

pub use app::{Item, Lab, LaunchOptions, LogState, RecorderFactory, TuiApp, parse_number};
pub use picture::ColourMode;
pub use terminal::restore;

use crate::app::identity;
use std::io::IsTerminal;

/// Draws the lab's current screen onto a ratatui frame (the real terminal
/// or a test backend).
pub fn draw(app: &mut TuiApp, frame: &mut ratatui::Frame) {
    view::draw(app, frame);
}

/// Runs the terminal lab until the student quits (or the process is told
/// to stop). The identity screen offers the id last remembered on this
/// computer; the id a session starts with is remembered once its log opened.
/// Colours are 24-bit when `COLORTERM` says so, else xterm's 256.
pub fn run(opts: LaunchOptions) -> Result<(), String> {
    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        return Err(
            "the terminal lab needs a terminal: standard input and output are not one".into(),
        );
    }
    let opts = opts.remembering();
    let colour = ColourMode::from_colorterm(std::env::var("COLORTERM").ok().as_deref());
    let stop = terminal::stop_flag().map_err(|e| format!("cannot watch for signals: {e}"))?;
    let mut app = TuiApp::new(opts, identity::last_student(), colour);
    terminal::run(&mut app, &stop).map_err(|e| format!("the terminal failed: {e}"))
}
