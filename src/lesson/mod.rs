//! Lessons as data: the RON schema, loading with precise errors, the checks
//! an instructor's file must pass, and the course embedded in the binary.

mod check;
mod course;
mod figures;
pub mod glsl;
mod hash;
mod load;
pub mod params;
mod schema;

pub use check::{
    Assets, Course, EXAM_MARKER, MAX_ASSET_SIDE, assets_for, check_lesson, check_lesson_as,
    lesson_files, load_course, load_course_as, load_dir, load_embedded, load_files, locate_assets,
};
pub use course::{ASSET_FILES, LESSON_FILES, embedded_asset};
pub use figures::{beside_figure, render_all, render_figure, step_figures, untitled};
pub use hash::{lesson_hash, without_answers};
pub use load::{LessonError, parse};
pub use schema::*;
