//! The eframe front end: thin views that turn input into
//! [`crate::app::Action`]s and draw the app state. Nothing here renders,
//! shades or grades.

mod course_view;
mod sphere_view;

pub use course_view::{
    CourseView, Lab, NUMBER_FIELD_LABEL, RecorderFactory, STUDENT_FIELD_LABEL, ShownImage,
};
pub use sphere_view::{SPHERE_IMAGE_LABEL, SphereView};

use crate::app::{SphereLab, identity};
use crate::lesson::Course;

/// The window's title, also eframe's app name (for its stored settings).
pub const WINDOW_TITLE: &str = "Shading Lab";

/// The window: titled [`WINDOW_TITLE`], 1000×700 points to begin with.
#[must_use]
pub fn native_options() -> eframe::NativeOptions {
    eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(WINDOW_TITLE)
            .with_inner_size([1000.0, 700.0])
            .with_min_inner_size([640.0, 480.0]),
        ..Default::default()
    }
}

/// Opens the lab window and runs it until it is closed.
pub fn run() -> Result<(), eframe::Error> {
    eframe::run_native(
        WINDOW_TITLE,
        native_options(),
        Box::new(|_cc| Ok(Box::new(SphereView::new(SphereLab::new())))),
    )
}

/// What the course window starts with.
pub struct LaunchOptions {
    /// The student, if the command line named one: no identity screen then
    /// (unless the id is invalid or the log cannot be opened).
    pub student: Option<String>,
    pub course: Course,
    /// The lesson (by id) to open first; the first lesson if `None`.
    pub lesson: Option<String>,
    /// The step of that lesson to open (from 0).
    pub step: Option<usize>,
    /// Opens the participation log for a student id; called once, when the
    /// student is known. Its error is shown on the identity screen.
    pub recorder: RecorderFactory,
}

/// Opens the course window and runs it until it is closed. The identity
/// screen offers the id last remembered on this computer; the id a session
/// starts with is remembered once its log opened.
pub fn run_course(opts: LaunchOptions) -> Result<(), eframe::Error> {
    let LaunchOptions {
        student,
        course,
        lesson,
        step,
        recorder,
    } = opts;
    let recorder: RecorderFactory = Box::new(move |id: &str| {
        let r = recorder(id)?;
        // Only a convenience for the next start: a failure costs nothing.
        let _ = identity::remember_student(id);
        Ok(r)
    });
    let opts = LaunchOptions {
        student,
        course,
        lesson,
        step,
        recorder,
    };
    let last = identity::last_student();
    eframe::run_native(
        WINDOW_TITLE,
        native_options(),
        Box::new(|_cc| Ok(Box::new(CourseView::new(opts, last)))),
    )
}

impl eframe::App for CourseView {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

impl eframe::App for SphereView {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}
