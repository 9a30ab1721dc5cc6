//! Who is working, and which session this is.
//!
//! The last student id is remembered in the platform's config folder
//! (`ProjectDirs::from("", "", "shadelab")`, file [`LAST_STUDENT_FILE`]) so
//! that the identity screen can offer it; the front end still asks every
//! time, so the next person at a shared PC does not inherit someone's log.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The file, in the config folder, that holds the last student id.
pub const LAST_STUDENT_FILE: &str = "last-student";

/// The longest student id, in characters.
pub const MAX_STUDENT_ID: usize = 64;

/// `id` trimmed, if it is 1 to [`MAX_STUDENT_ID`] characters of ASCII
/// letters, digits, '.', '_', '-' and '@' (a login or an e-mail address);
/// otherwise a message saying what is wrong.
pub fn valid_student_id(id: &str) -> Result<String, String> {
    let id = id.trim();
    if id.is_empty() {
        return Err("Type your student id (for example your university login).".into());
    }
    let n = id.chars().count();
    if n > MAX_STUDENT_ID {
        return Err(format!(
            "A student id has at most {MAX_STUDENT_ID} characters; this one has {n}."
        ));
    }
    if let Some(bad) = id
        .chars()
        .find(|&c| !(c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '@')))
    {
        let what = if bad.is_whitespace() {
            "a space".to_string()
        } else {
            format!("'{bad}'")
        };
        return Err(format!(
            "A student id may contain letters, digits, '.', '_', '-' and '@', not {what}."
        ));
    }
    Ok(id.to_string())
}

/// The platform config folder of the lab, if the platform has one.
fn config_dir() -> Option<PathBuf> {
    directories::ProjectDirs::from("", "", "shadelab").map(|d| d.config_dir().to_path_buf())
}

/// The last student id remembered on this computer; `None` if there is none
/// or it is not a valid id (a damaged file is ignored, never trusted).
#[must_use]
pub fn last_student() -> Option<String> {
    last_student_in(&config_dir()?)
}

/// Remembers `id` (validated first) as the last student on this computer.
pub fn remember_student(id: &str) -> Result<(), String> {
    let dir = config_dir().ok_or("this platform has no config folder")?;
    remember_student_in(&dir, id)
}

/// [`last_student`] with the config folder given.
#[must_use]
pub fn last_student_in(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join(LAST_STUDENT_FILE)).ok()?;
    valid_student_id(&text).ok()
}

/// [`remember_student`] with the config folder given (created if missing).
/// Written to a temporary file and renamed, so a crash leaves the old id or
/// the new one, never half of one.
pub fn remember_student_in(dir: &Path, id: &str) -> Result<(), String> {
    let id = valid_student_id(id)?;
    let fail = |what: &str, e: std::io::Error| format!("{what} {}: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(|e| fail("cannot create", e))?;
    let tmp = dir.join(format!("{LAST_STUDENT_FILE}.tmp"));
    std::fs::write(&tmp, format!("{id}\n")).map_err(|e| fail("cannot write in", e))?;
    std::fs::rename(&tmp, dir.join(LAST_STUDENT_FILE)).map_err(|e| fail("cannot write in", e))
}

/// A fresh session id: 16 hex characters, the first 8 bytes of SHA-256 of
/// the time in nanoseconds since the Unix epoch and the process id. Unique
/// enough to tell one student's sessions apart; not a secret.
#[must_use]
pub fn new_session_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let mut h = Sha256::new();
    h.update(nanos.to_le_bytes());
    h.update(std::process::id().to_le_bytes());
    h.finalize()[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_trimmed_and_checked() {
        assert_eq!(
            valid_student_id("  alice.b@uni-x.de \n"),
            Ok("alice.b@uni-x.de".into())
        );
        assert_eq!(valid_student_id("s_123"), Ok("s_123".into()));
        let long = "a".repeat(MAX_STUDENT_ID);
        assert_eq!(valid_student_id(&long), Ok(long.clone()));
        for (bad, says) in [
            ("", "Type your student id"),
            ("   ", "Type your student id"),
            ("ann lee", "not a space"),
            ("ann/lee", "not '/'"),
            ("jürgen", "not 'ü'"),
        ] {
            let err = valid_student_id(bad).expect_err(bad);
            assert!(err.contains(says), "{bad:?}: {err}");
        }
        let err = valid_student_id(&format!("{long}a")).expect_err("65 characters");
        assert!(
            err.contains("at most 64") && err.contains("has 65"),
            "{err}"
        );
    }

    #[test]
    fn the_last_student_is_remembered_in_the_folder() {
        let dir = tempfile::tempdir().expect("temp dir");
        let config = dir.path().join("config");
        assert_eq!(last_student_in(&config), None, "nothing remembered yet");
        remember_student_in(&config, " bob ").expect("writes");
        assert_eq!(last_student_in(&config), Some("bob".into()));
        remember_student_in(&config, "carol").expect("overwrites");
        assert_eq!(last_student_in(&config), Some("carol".into()));
        assert!(remember_student_in(&config, "not valid").is_err());
        assert_eq!(last_student_in(&config), Some("carol".into()), "kept");
        std::fs::write(config.join(LAST_STUDENT_FILE), "a b c").expect("damage");
        assert_eq!(last_student_in(&config), None, "a damaged file is ignored");
    }

    #[test]
    fn session_ids_are_16_hex_digits_and_differ() {
        let a = new_session_id();
        assert_eq!(a.len(), 16);
        assert!(
            a.chars()
                .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
        );
        std::thread::sleep(std::time::Duration::from_millis(1));
        assert_ne!(a, new_session_id());
    }
}
