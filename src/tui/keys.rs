//! Keys to commands: a pure mapping, testable without a terminal.
//!
//! A [`Command`] is what the student asked for, before the lab's state says
//! what it means (which parameter "+" changes, whether the light can move);
//! the session turns commands into [`crate::app::LabAction`]s.
//!
//! The letters a–f pick choices, so nothing else uses them; the plain-key
//! alternative to Shift+arrows for the light is the diamond i (up), j
//! (left), k (right), m (down), for terminals that swallow Shift.

use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

/// Degrees the light turns per Shift+arrow (or i/j/k/m) press.
pub const LIGHT_STEP_DEG: f32 = crate::app::LIGHT_KEY_STEP_DEG as f32;

/// How many small steps a big step (PgUp/PgDn, H/L) is.
pub const BIG_STEP: i32 = 10;

/// What a key asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Quit (q, Esc on the identity screen, Ctrl-C anywhere).
    Quit,
    /// Show or hide the list of keys.
    Help,
    NextStep,
    PrevStep,
    NextLesson,
    PrevLesson,
    /// Select the next (Tab) or previous (Shift-Tab) control of a scene.
    NextItem,
    PrevItem,
    /// Change the selected control by this many of its steps.
    Adjust(i32),
    /// Turn the light as seen in the picture: +1 right / up, −1 left / down,
    /// by [`LIGHT_STEP_DEG`] each.
    MoveLight {
        right: i32,
        up: i32,
    },
    /// Put the scene back to the lesson's values.
    ResetScene,
    /// Start the lesson afresh (asks first).
    ResetLesson,
    /// Pick (or toggle) choice `i`, from 0.
    Choose(usize),
    /// Submit the answer; on the identity screen, start.
    Submit,
    /// Scroll the step's text by this many lines (negative: up).
    Scroll(i32),
    /// Show or hide the question's hint.
    ToggleHint,
    /// A character typed into a text field (the student id, a number).
    Type(char),
    /// Backspace in a text field.
    Erase,
    /// Yes / no to a question the lab asked (a lesson reset).
    Yes,
    No,
}

/// What the keys currently mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyMode {
    /// The "who is working?" screen: keys type the id.
    Identity,
    /// The lab; `number` when a numeric answer is being typed (digits and
    /// the number's signs go into the field then).
    Lab { number: bool },
    /// The list of keys is shown: any key closes it.
    Help,
    /// The lab asked a yes/no question.
    Confirm,
}

/// The command `key` gives in `mode`, if any. Key releases (reported by
/// terminals with the kitty protocol) give none.
#[must_use]
pub fn command(key: KeyEvent, mode: KeyMode) -> Option<Command> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    let alt = key.modifiers.contains(KeyModifiers::ALT);
    let shift = key.modifiers.contains(KeyModifiers::SHIFT);
    // Raw mode delivers Ctrl-C as a key, not a signal: it quits everywhere.
    if ctrl && matches!(key.code, KeyCode::Char('c' | 'C')) {
        return Some(Command::Quit);
    }
    if ctrl || alt {
        return None;
    }
    match mode {
        KeyMode::Help => Some(Command::Help),
        KeyMode::Confirm => match key.code {
            KeyCode::Char('y' | 'Y') => Some(Command::Yes),
            KeyCode::Char('n' | 'N') | KeyCode::Esc => Some(Command::No),
            _ => None,
        },
        KeyMode::Identity => match key.code {
            KeyCode::Enter => Some(Command::Submit),
            KeyCode::Esc => Some(Command::Quit),
            KeyCode::Backspace => Some(Command::Erase),
            KeyCode::Char(c) if !c.is_control() => Some(Command::Type(c)),
            _ => None,
        },
        KeyMode::Lab { number } => lab(key.code, shift, number),
    }
}

fn lab(code: KeyCode, shift: bool, number: bool) -> Option<Command> {
    use Command as C;
    if number {
        match code {
            KeyCode::Char(c @ ('0'..='9' | '.' | ',' | '-' | '+' | 'e' | 'E' | ' ')) => {
                return Some(C::Type(c));
            }
            KeyCode::Backspace => return Some(C::Erase),
            _ => {}
        }
    }
    Some(match code {
        KeyCode::Left if shift => C::MoveLight { right: -1, up: 0 },
        KeyCode::Right if shift => C::MoveLight { right: 1, up: 0 },
        KeyCode::Up if shift => C::MoveLight { right: 0, up: 1 },
        KeyCode::Down if shift => C::MoveLight { right: 0, up: -1 },
        KeyCode::Left => C::PrevStep,
        KeyCode::Right => C::NextStep,
        KeyCode::Up => C::Scroll(-1),
        KeyCode::Down => C::Scroll(1),
        KeyCode::Home => C::Scroll(i32::MIN),
        KeyCode::End => C::Scroll(i32::MAX),
        KeyCode::Tab if shift => C::PrevItem,
        KeyCode::Tab => C::NextItem,
        KeyCode::BackTab => C::PrevItem,
        KeyCode::PageUp => C::Adjust(BIG_STEP),
        KeyCode::PageDown => C::Adjust(-BIG_STEP),
        KeyCode::Enter => C::Submit,
        KeyCode::Esc => return None,
        KeyCode::Char(c) => match c {
            'q' | 'Q' => C::Quit,
            '?' => C::Help,
            'n' => C::NextStep,
            'p' => C::PrevStep,
            ']' => C::NextLesson,
            '[' => C::PrevLesson,
            '+' | '=' | 'l' => C::Adjust(1),
            '-' | '_' | 'h' => C::Adjust(-1),
            'L' => C::Adjust(BIG_STEP),
            'H' => C::Adjust(-BIG_STEP),
            'i' => C::MoveLight { right: 0, up: 1 },
            'm' => C::MoveLight { right: 0, up: -1 },
            'j' => C::MoveLight { right: -1, up: 0 },
            'k' => C::MoveLight { right: 1, up: 0 },
            'r' => C::ResetScene,
            'R' => C::ResetLesson,
            't' => C::ToggleHint,
            '1'..='6' => C::Choose(c as usize - '1' as usize),
            'a'..='f' => C::Choose(c as usize - 'a' as usize),
            'A'..='F' => C::Choose(c as usize - 'A' as usize),
            _ => return None,
        },
        _ => return None,
    })
}

/// Every key of the lab, as `?` lists them: (keys, what they do).
pub const HELP: &[(&str, &str)] = &[
    (
        "→ / n, ← / p",
        "next / previous step (→ on a lesson's last step: the next lesson)",
    ),
    ("] / [", "next / previous lesson"),
    ("↑ / ↓, Home / End", "scroll the step's text"),
    (
        "Tab / Shift-Tab",
        "select the next / previous control of a scene",
    ),
    (
        "+ / −  or  l / h",
        "change the selected control by its small step",
    ),
    (
        "PgUp / PgDn  or  L / H",
        "change it by a big step (10 small ones)",
    ),
    (
        "Shift+arrows  or  i j k m",
        "move the light up, left, right, down (5° a press)",
    ),
    ("r", "put the scene back to the lesson's values"),
    (
        "1–6  or  a–f",
        "pick a choice (toggle, where several may be right)",
    ),
    ("0–9 . , − e, Backspace", "type a numeric answer"),
    ("Enter", "submit the answer"),
    ("t", "show / hide the question's hint"),
    (
        "R",
        "start this lesson afresh (asks first; the log keeps everything)",
    ),
    ("?", "show / hide this list"),
    (
        "q, Ctrl-C",
        "quit (asks again if some work is not saved yet)",
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    fn with(code: KeyCode, m: KeyModifiers) -> KeyEvent {
        KeyEvent::new(code, m)
    }

    const LAB: KeyMode = KeyMode::Lab { number: false };

    #[test]
    fn steps_and_lessons() {
        for (k, c) in [
            (KeyCode::Right, Command::NextStep),
            (KeyCode::Char('n'), Command::NextStep),
            (KeyCode::Left, Command::PrevStep),
            (KeyCode::Char('p'), Command::PrevStep),
            (KeyCode::Char(']'), Command::NextLesson),
            (KeyCode::Char('['), Command::PrevLesson),
        ] {
            assert_eq!(command(key(k), LAB), Some(c), "{k:?}");
        }
    }

    #[test]
    fn parameters_small_and_big_steps() {
        for (k, c) in [
            (key(KeyCode::Tab), Command::NextItem),
            (key(KeyCode::BackTab), Command::PrevItem),
            (
                with(KeyCode::BackTab, KeyModifiers::SHIFT),
                Command::PrevItem,
            ),
            (with(KeyCode::Tab, KeyModifiers::SHIFT), Command::PrevItem),
            (key(KeyCode::Char('+')), Command::Adjust(1)),
            (
                with(KeyCode::Char('+'), KeyModifiers::SHIFT),
                Command::Adjust(1),
            ),
            (key(KeyCode::Char('=')), Command::Adjust(1)),
            (key(KeyCode::Char('-')), Command::Adjust(-1)),
            (key(KeyCode::Char('l')), Command::Adjust(1)),
            (key(KeyCode::Char('h')), Command::Adjust(-1)),
            (key(KeyCode::PageUp), Command::Adjust(10)),
            (key(KeyCode::PageDown), Command::Adjust(-10)),
            (
                with(KeyCode::Char('L'), KeyModifiers::SHIFT),
                Command::Adjust(10),
            ),
            (
                with(KeyCode::Char('H'), KeyModifiers::SHIFT),
                Command::Adjust(-10),
            ),
        ] {
            assert_eq!(command(k, LAB), Some(c), "{k:?}");
        }
    }

    #[test]
    fn light_keys_shift_arrows_and_the_plain_diamond() {
        let s = KeyModifiers::SHIFT;
        let mv = |right, up| Some(Command::MoveLight { right, up });
        assert_eq!(command(with(KeyCode::Left, s), LAB), mv(-1, 0));
        assert_eq!(command(with(KeyCode::Right, s), LAB), mv(1, 0));
        assert_eq!(command(with(KeyCode::Up, s), LAB), mv(0, 1));
        assert_eq!(command(with(KeyCode::Down, s), LAB), mv(0, -1));
        assert_eq!(command(key(KeyCode::Char('j')), LAB), mv(-1, 0));
        assert_eq!(command(key(KeyCode::Char('k')), LAB), mv(1, 0));
        assert_eq!(command(key(KeyCode::Char('i')), LAB), mv(0, 1));
        assert_eq!(command(key(KeyCode::Char('m')), LAB), mv(0, -1));
    }

    #[test]
    fn choices_by_digit_and_letter_never_clash() {
        for (i, (d, l)) in ('1'..='6').zip('a'..='f').enumerate() {
            assert_eq!(
                command(key(KeyCode::Char(d)), LAB),
                Some(Command::Choose(i))
            );
            assert_eq!(
                command(key(KeyCode::Char(l)), LAB),
                Some(Command::Choose(i))
            );
            let upper = l.to_ascii_uppercase();
            assert_eq!(
                command(with(KeyCode::Char(upper), KeyModifiers::SHIFT), LAB),
                Some(Command::Choose(i))
            );
        }
        assert_eq!(command(key(KeyCode::Char('7')), LAB), None);
        assert_eq!(command(key(KeyCode::Char('g')), LAB), None);
        assert_eq!(command(key(KeyCode::Enter), LAB), Some(Command::Submit));
    }

    #[test]
    fn quitting_and_help() {
        assert_eq!(command(key(KeyCode::Char('q')), LAB), Some(Command::Quit));
        let ctrl_c = with(KeyCode::Char('c'), KeyModifiers::CONTROL);
        for mode in [
            LAB,
            KeyMode::Lab { number: true },
            KeyMode::Identity,
            KeyMode::Help,
            KeyMode::Confirm,
        ] {
            assert_eq!(command(ctrl_c, mode), Some(Command::Quit), "{mode:?}");
        }
        assert_eq!(command(key(KeyCode::Char('?')), LAB), Some(Command::Help));
        assert_eq!(
            command(key(KeyCode::Char('x')), KeyMode::Help),
            Some(Command::Help),
            "any key closes the help"
        );
        assert_eq!(
            command(with(KeyCode::Char('s'), KeyModifiers::CONTROL), LAB),
            None
        );
    }

    #[test]
    fn typing_a_number_takes_digits_and_signs() {
        let num = KeyMode::Lab { number: true };
        for c in ['0', '5', '.', ',', '-', '+', 'e'] {
            assert_eq!(command(key(KeyCode::Char(c)), num), Some(Command::Type(c)));
        }
        assert_eq!(command(key(KeyCode::Backspace), num), Some(Command::Erase));
        assert_eq!(command(key(KeyCode::Enter), num), Some(Command::Submit));
        assert_eq!(command(key(KeyCode::Right), num), Some(Command::NextStep));
        assert_eq!(command(key(KeyCode::Char('q')), num), Some(Command::Quit));
    }

    #[test]
    fn identity_screen_types_the_id() {
        let m = KeyMode::Identity;
        assert_eq!(
            command(key(KeyCode::Char('q')), m),
            Some(Command::Type('q'))
        );
        assert_eq!(command(key(KeyCode::Backspace), m), Some(Command::Erase));
        assert_eq!(command(key(KeyCode::Enter), m), Some(Command::Submit));
        assert_eq!(command(key(KeyCode::Esc), m), Some(Command::Quit));
    }

    #[test]
    fn confirmation_is_yes_or_no() {
        let m = KeyMode::Confirm;
        assert_eq!(command(key(KeyCode::Char('y')), m), Some(Command::Yes));
        assert_eq!(command(key(KeyCode::Char('n')), m), Some(Command::No));
        assert_eq!(command(key(KeyCode::Esc), m), Some(Command::No));
        assert_eq!(command(key(KeyCode::Char('q')), m), None);
    }

    #[test]
    fn releases_are_ignored() {
        let mut k = key(KeyCode::Right);
        k.kind = KeyEventKind::Release;
        assert_eq!(command(k, LAB), None);
    }

    /// The letters a–f pick choices: no other command may use them.
    #[test]
    fn help_lists_every_plain_letter_used() {
        for c in 'a'..='z' {
            let Some(cmd) = command(key(KeyCode::Char(c)), LAB) else {
                continue;
            };
            if ('a'..='f').contains(&c) {
                assert!(matches!(cmd, Command::Choose(_)), "{c} → {cmd:?}");
                continue;
            }
            let listed = HELP.iter().any(|(keys, _)| {
                keys.split(|k: char| k.is_whitespace() || k == '/' || k == ',')
                    .any(|token| token == c.to_string())
            });
            assert!(listed, "'{c}' ({cmd:?}) is missing from the help");
        }
    }
}
