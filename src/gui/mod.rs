//! The eframe front end: thin views that turn input into
//! [`crate::app::Action`]s and draw the app state. Nothing here renders,
//! shades or grades.

mod sphere_view;

pub use sphere_view::{SPHERE_IMAGE_LABEL, SphereView};

use crate::app::SphereLab;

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

impl eframe::App for SphereView {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}
