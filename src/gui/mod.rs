//! The eframe front end: thin views that turn input into
//! [`crate::app::Action`]s and draw the app state. Nothing here renders,
//! shades or grades.

mod course_view;
mod sphere_view;

pub use course_view::{
    COPY_EQUATION_LABEL, CourseView, EXPOSURE_LABEL, KEY_LIGHT_STEP, Lab, NUMBER_FIELD_LABEL,
    RecorderFactory, SCENE_IMAGE_LABEL, STUDENT_FIELD_LABEL, ShownImage,
};
pub use sphere_view::{SPHERE_IMAGE_LABEL, SphereView};

pub use crate::app::LaunchOptions;
use crate::app::{SphereLab, identity};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, mpsc};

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

/// What an instructor's launch adds to the window.
#[derive(Debug, Default, Clone)]
pub struct WindowOptions {
    /// Save the window as a PNG once it has drawn, then close it.
    pub screenshot: Option<PathBuf>,
    /// Reload the course from this folder whenever a file in it changes,
    /// showing its errors in a banner instead of failing.
    pub watch: Option<PathBuf>,
}

/// The frames drawn before `--screenshot` takes its picture: the pictures
/// are rendered within a frame, but the layout settles over two or three.
const SCREENSHOT_AFTER_FRAMES: u32 = 4;

/// Opens the course window and runs it until it is closed. The identity
/// screen offers the id last remembered on this computer; the id a session
/// starts with is remembered once its log opened.
///
/// With [`WindowOptions::screenshot`] the window closes itself after
/// saving the picture; its error (if saving failed) is returned.
pub fn run_course(opts: LaunchOptions, window: WindowOptions) -> Result<(), String> {
    let opts = opts.remembering();
    let last = identity::last_student();
    let wanted = window.screenshot.is_some();
    let saved: Arc<Mutex<Option<Result<(), String>>>> = Arc::default();
    let result = Arc::clone(&saved);
    let mut native = native_options();
    if window.screenshot.is_some() {
        // The same window every time: the size given, not the one a user
        // left the lab at.
        native.persist_window = false;
    }
    eframe::run_native(
        WINDOW_TITLE,
        native,
        Box::new(move |cc| {
            let watch = match &window.watch {
                Some(dir) => Some(Watch::new(dir, &cc.egui_ctx)?),
                None => None,
            };
            Ok(Box::new(LabApp {
                view: CourseView::new(opts, last),
                screenshot: window.screenshot.map(|path| Screenshot {
                    path,
                    frames: 0,
                    requested: false,
                    saved: result,
                }),
                watch,
                frame_log: FrameLog::from_env(),
            }))
        }),
    )
    .map_err(|e| format!("cannot open the lab window: {e}"))?;
    let outcome = saved.lock().map(|mut s| s.take()).unwrap_or(None);
    match outcome {
        Some(r) => r,
        None if wanted => Err("--screenshot: the window closed before it was taken".into()),
        None => Ok(()),
    }
}

/// The course window with what an instructor's launch adds.
struct LabApp {
    view: CourseView,
    screenshot: Option<Screenshot>,
    watch: Option<Watch>,
    frame_log: Option<FrameLog>,
}

/// A `--screenshot` under way.
struct Screenshot {
    path: PathBuf,
    frames: u32,
    requested: bool,
    /// Set by the screenshot's callback; read after the window closed.
    saved: Arc<Mutex<Option<Result<(), String>>>>,
}

impl Screenshot {
    /// Counts a frame; asks for the picture once the window has settled,
    /// and closes the window once it is saved.
    fn frame(&mut self, ctx: &egui::Context) {
        self.frames += 1;
        let done = self.saved.lock().map(|s| s.is_some()).unwrap_or(true);
        if done {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        if !self.requested && self.frames >= SCREENSHOT_AFTER_FRAMES {
            self.requested = true;
            let path = self.path.clone();
            let saved = Arc::clone(&self.saved);
            let wake = ctx.clone();
            ctx.request_screenshot(move |image| {
                let result = save_png(&image, &path);
                if let Ok(mut s) = saved.lock() {
                    *s = Some(result);
                }
                wake.request_repaint();
            });
        }
        ctx.request_repaint();
    }
}

/// Writes an egui screenshot as an 8-bit sRGB PNG.
fn save_png(image: &egui::ColorImage, path: &Path) -> Result<(), String> {
    let [w, h] = image.size;
    let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let (w, h) = (
        u32::try_from(w).map_err(|e| e.to_string())?,
        u32::try_from(h).map_err(|e| e.to_string())?,
    );
    image::RgbaImage::from_raw(w, h, bytes)
        .ok_or("--screenshot: the window's pixels do not fill its size")?
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| format!("--screenshot: {}: {e}", path.display()))
}

/// `--watch`: the course folder's changes, as they arrive.
struct Watch {
    dir: PathBuf,
    changes: mpsc::Receiver<()>,
    // Watching stops when it is dropped.
    _watcher: notify::RecommendedWatcher,
}

impl Watch {
    fn new(
        dir: &Path,
        ctx: &egui::Context,
    ) -> Result<Self, Box<dyn std::error::Error + Send + Sync>> {
        use notify::Watcher as _;
        let (tx, changes) = mpsc::channel();
        let wake = ctx.clone();
        let mut watcher =
            notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
                if event.is_ok_and(|e| !e.kind.is_access()) {
                    let _ = tx.send(());
                    // An idle window sleeps until something asks it to draw.
                    wake.request_repaint();
                }
            })
            .map_err(|e| format!("--watch: {}: {e}", dir.display()))?;
        watcher
            .watch(dir, notify::RecursiveMode::Recursive)
            .map_err(|e| format!("--watch: {}: {e}", dir.display()))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            changes,
            _watcher: watcher,
        })
    }

    /// Whether the folder changed since the last call (all the changes
    /// that arrived count as one: an editor's save is several events).
    fn changed(&self) -> bool {
        let mut any = false;
        while self.changes.try_recv().is_ok() {
            any = true;
        }
        any
    }
}

/// `SHADELAB_FRAME_LOG=FILE` appends, per frame, the milliseconds the
/// view took (rendering and uploading pictures included), the pictures
/// rendered so far, whether the light was being dragged (1 or 0) and the
/// milliseconds since the previous frame began (its frame time, painting
/// included; 0 on the first) and the side of the last picture rendered (a
/// preview's while dragging): how the frame time while dragging is
/// measured.
struct FrameLog {
    out: std::io::BufWriter<std::fs::File>,
    last: Option<std::time::Instant>,
}

impl FrameLog {
    fn from_env() -> Option<Self> {
        let path = std::env::var_os("SHADELAB_FRAME_LOG")?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .ok()?;
        Some(Self {
            out: std::io::BufWriter::new(file),
            last: None,
        })
    }
}

impl eframe::App for LabApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        if let Some(w) = &self.watch
            && w.changed()
        {
            self.view.reload(crate::lesson::load_dir(&w.dir));
        }
        let start = std::time::Instant::now();
        self.view.show(ui);
        if let Some(log) = &mut self.frame_log {
            use std::io::Write as _;
            let interval = log.last.map_or(0.0, |t| (start - t).as_secs_f64() * 1e3);
            log.last = Some(start);
            let _ = writeln!(
                log.out,
                "{:.3} {} {} {:.3} {}",
                start.elapsed().as_secs_f64() * 1e3,
                self.view.renders(),
                u8::from(self.view.dragging()),
                interval,
                self.view.last_side()
            );
            let _ = log.out.flush();
        }
        if let Some(s) = &mut self.screenshot {
            s.frame(ui.ctx());
        }
    }
}

impl eframe::App for SphereView {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}
