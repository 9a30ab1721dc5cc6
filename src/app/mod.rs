//! The front-end-agnostic state of the lab (filled in by the first-window work).
