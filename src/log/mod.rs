//! The participation log: JSON Lines, one event per line (`docs/LOG.md`).

mod event;

pub use event::{
    AnswerValue, Event, EventKind, Grade, LOG_VERSION, Mode, ParamValue, now_rfc3339, rfc3339,
};
