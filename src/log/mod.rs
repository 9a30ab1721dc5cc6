//! The participation log: JSON Lines, one event per line (`docs/LOG.md`).

mod event;
pub mod exam;
pub mod report;
mod store;
mod writer;

pub use event::{
    AnswerValue, Event, EventKind, Grade, LOG_VERSION, Mode, ParamValue, now_rfc3339, rfc3339,
};
pub use store::{
    BadLine, ExportReport, Recovery, TornTail, default_log_path, export, log_file_name, open_log,
    read_log,
};
pub use writer::{Ack, FileSink, LogError, LogWriter, Sink, Status};
