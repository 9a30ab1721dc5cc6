//! The command line: `shadelab` opens the lab window, `shadelab render`
//! renders the lab sphere to a file or times the renderer.
//!
//! Every failure is one line on stderr, `error: --flag: what was expected`,
//! with exit code 2 for bad usage or values and 1 for I/O failures.

mod bench;
mod course;
mod parse;
mod report;
mod timing;

use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};
use parse::{Rgb, Size};
use shadelab::render::camera::Camera;
use shadelab::render::mesh::Shading;
use shadelab::render::slides::{DiagramKind, DiagramRequest};
use shadelab::render::{
    BumpSpec, DEFAULT_TOLERANCE, Film, FilmError, FilmFormat, MeshSpec, NormalMapSpec,
    NormalTransform, Object, PixelMode, RenderSettings, Renderer, Scene,
};
use shadelab::shade::brdf::Brdf;
use shadelab::{Light, Material};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Shading Lab: an exact CPU renderer of a lit "lab sphere".
///
/// Without a subcommand, opens the lab window. `shadelab render` writes the
/// sphere to an image file or times the renderer.
#[derive(Debug, Parser)]
#[command(name = "shadelab", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    #[command(flatten)]
    pub launch: LaunchArgs,

    #[command(flatten)]
    pub window: WindowArgs,
}

/// What an instructor adds to the lab window's launch.
#[derive(Debug, Args)]
pub struct WindowArgs {
    /// Reload the lessons whenever a file in the --lessons folder changes;
    /// a lesson with errors is shown in a banner (file:line:column) and
    /// the course stays as it was.
    #[arg(long, requires = "lessons")]
    pub watch: bool,

    /// Draw the window once, save it as this PNG and exit (for
    /// documentation and tests).
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<PathBuf>,
}

/// How the lab window starts (without a subcommand).
#[derive(Debug, Args)]
pub struct LaunchArgs {
    /// Who is working: skips the "who is working?" question.
    #[arg(long, value_name = "ID")]
    pub student: Option<String>,

    /// The participation log to write (default: the platform's data
    /// directory, a file named after the student).
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,

    /// Read the course from this folder instead of the built-in one.
    #[arg(long, value_name = "DIR")]
    pub lessons: Option<PathBuf>,

    /// Open this lesson (by id) first.
    #[arg(long, value_name = "ID")]
    pub lesson: Option<String>,

    /// Open this step of --lesson (from 0).
    #[arg(long, value_name = "N", requires = "lesson")]
    pub step: Option<usize>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render the lab sphere (or any scene of the lecture's toolbox, or a
    /// diagram) to a PNG, PFM or EXR file, or time the renderer.
    ///
    /// The scene: a unit sphere at the origin seen head-on by an orthographic
    /// camera (V = +z), the image covering x, y in [-1.1, 1.1], x to the
    /// right, y up. Colours and light intensities are linear RGB, where 1 is
    /// white; values above 1 are allowed. A value starting with '-' may be
    /// given as `--light-dir -1,1,1` or `--light-dir=-1,1,1`.
    #[command(after_help = "Examples:
  shadelab render --out sphere.png
  shadelab render --model phong --light-dir -1,1,1 --shininess 64 --out phong.png
  shadelab render --light-dir 1,1,1 --light-dir -1,0,1 --light-color 1,0.2,0.2 --light-color 0.2,0.2,1 --out two.pfm
  shadelab render --light-az 135 --light-el 45 --size 640x480 --pixel centre --out s.exr
  shadelab render --size 512 --repeat 500")]
    Render(Box<RenderArgs>),

    /// The lab in a terminal, for SSH or a machine without a desktop: the
    /// same lessons, questions and participation log as the window. Press ?
    /// in it for every key.
    #[command(after_help = "Examples:
  shadelab tui --student ada
  shadelab tui --student ada --lesson phong-model --step 2
  shadelab tui --lessons my_lessons/ --log /tmp/ada.jsonl")]
    Tui(LaunchArgs),

    /// Print the daily-mean top-of-atmosphere insolation at a latitude on a
    /// day of the year, in W/m²: Q = (S0/π)(h0·sin φ·sin δ + cos φ·cos δ·sin h0),
    /// S0 = 1361 W/m², at 1 AU, with δ = 23.44°·sin(360°·(284 + N)/365).
    #[command(after_help = "Examples:
  shadelab insolation --lat 52 --day 172
  shadelab insolation --lat=-90 --day 355")]
    Insolation(InsolationArgs),

    /// Check lesson files: parse, validate, render every scene and choice
    /// once. One line per lesson; exit code 1 on any problem.
    #[command(after_help = "Examples:
  shadelab check                     # the built-in course
  shadelab check lessons/            # a folder of lessons
  shadelab check my_lesson.ron")]
    Check(course::CheckArgs),

    /// List the course's lessons and their steps (--json for scripts).
    Lessons(course::LessonsArgs),

    /// Copy a student's participation log for handing in.
    Export(ExportArgs),

    /// Merge students' logs: verify grading, per-question results, gradebook
    /// CSV, charts.
    Report(report::ReportArgs),

    /// Write a student copy of a course without its answers, and the answer
    /// key apart.
    Exam(report::ExamArgs),

    /// Time every scene family against its error: each competitor (centre
    /// mode, uniform 4×4 and 16×16, the naive loop, the adaptive default)
    /// against an f64 reference, with the Pareto front. Takes minutes;
    /// --quick takes seconds.
    #[command(after_help = "Examples:
  shadelab bench --quick
  shadelab bench --plot pareto.png
  shadelab bench --family lab-sphere --json > sphere.json")]
    Bench(bench::BenchArgs),
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// Where to write the copy.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,

    /// Whose log (default: the last student who worked on this computer).
    #[arg(long, value_name = "ID")]
    pub student: Option<String>,

    /// The log to copy instead of the student's default one.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,

    /// Overwrite --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// `shadelab export`.
pub fn export(args: &ExportArgs) -> Result<String, CliError> {
    let src = match (&args.log, &args.student) {
        (Some(log), _) => log.clone(),
        (None, student) => {
            let student = match student {
                Some(s) => s.clone(),
                None => shadelab::app::identity::last_student().ok_or_else(|| {
                    CliError::Usage("--student: expected the student whose log to copy (no one has used this computer's lab yet)".into())
                })?,
            };
            shadelab::app::identity::valid_student_id(&student)
                .map_err(|e| CliError::Usage(format!("--student: {e}")))?;
            shadelab::log::default_log_path(&student).ok_or_else(|| {
                CliError::Io("--log: this system has no data directory; give the log's path".into())
            })?
        }
    };
    if !src.is_file() {
        return Err(CliError::Io(format!(
            "--log: no log at '{}' (give the log with --log FILE or the student with --student ID)",
            src.display()
        )));
    }
    if args.out.exists() && !args.force {
        return Err(CliError::Usage(format!(
            "--out: '{}' exists; add --force to replace it",
            args.out.display()
        )));
    }
    let report = shadelab::log::export(&src, &args.out, args.force)
        .map_err(|e| CliError::Io(format!("--out: {e}")))?;
    Ok(format!(
        "wrote {} ({} events, {} bytes{})",
        args.out.display(),
        report.events,
        report.bytes,
        if report.bad_lines > 0 {
            format!(", {} unreadable lines copied as they are", report.bad_lines)
        } else {
            String::new()
        }
    ))
}

/// What both labs (the window and the terminal) start from: the checked
/// course and the factory that opens the student's participation log.
fn prepare(
    args: &LaunchArgs,
) -> Result<(shadelab::lesson::Course, shadelab::gui::RecorderFactory), CliError> {
    let course = course::course(args.lessons.as_ref())?;
    if let Some(id) = &args.lesson
        && course.lesson(id).is_none()
    {
        return Err(CliError::Usage(format!(
            "--lesson: no lesson '{id}' in the course"
        )));
    }
    if let Some(s) = &args.student {
        shadelab::app::identity::valid_student_id(s)
            .map_err(|e| CliError::Usage(format!("--student: {e}")))?;
    }
    let log = args.log.clone();
    let recorder: shadelab::gui::RecorderFactory = Box::new(move |student: &str| {
        let path = match &log {
            Some(p) => p.clone(),
            None => shadelab::log::default_log_path(student)
                .ok_or("this system has no data directory; start the lab with --log FILE")?,
        };
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let (writer, recovery) =
            shadelab::log::open_log(&path, student).map_err(|e| e.to_string())?;
        for notice in recovery.notices() {
            let _ = writeln!(std::io::stderr(), "note: {notice}");
        }
        // The earlier sessions' events: the lab resumes where they stopped.
        let history = shadelab::log::read_log(&path)
            .map(|(events, _)| events.into_iter().map(|(_, e)| e).collect())
            .unwrap_or_default();
        Ok(Box::new(shadelab::app::WithHistory {
            inner: writer,
            history,
        }) as Box<dyn shadelab::app::Recorder + Send>)
    });
    Ok((course, recorder))
}

/// Opens the terminal lab on the course.
fn tui(args: &LaunchArgs) -> Result<(), CliError> {
    let (course, recorder) = prepare(args)?;
    shadelab::tui::run(shadelab::tui::LaunchOptions {
        student: args.student.clone(),
        course,
        lesson: args.lesson.clone(),
        step: args.step,
        recorder,
    })
    .map_err(CliError::Io)
}

/// Opens the lab window on the course.
fn launch(args: &LaunchArgs, window: &WindowArgs) -> Result<(), CliError> {
    if let Some(p) = &window.screenshot
        && !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(CliError::Usage(format!(
            "--screenshot: expected a file name ending in .png, got '{}'",
            p.display()
        )));
    }
    let (course, recorder) = prepare(args)?;
    shadelab::gui::run_course(
        shadelab::gui::LaunchOptions {
            student: args.student.clone(),
            course,
            lesson: args.lesson.clone(),
            step: args.step,
            recorder,
        },
        shadelab::gui::WindowOptions {
            screenshot: window.screenshot.clone(),
            watch: window.watch.then(|| args.lessons.clone()).flatten(),
        },
    )
    .map_err(CliError::Io)
}

#[derive(Debug, Args)]
pub struct InsolationArgs {
    /// Latitude in degrees, -90 (south pole) to 90 (north pole).
    #[arg(long, value_name = "DEG", value_parser = parse::latitude, allow_hyphen_values = true)]
    pub lat: f32,

    /// Day of the year, 1 (1 January) to 366.
    #[arg(long, value_name = "N", value_parser = parse::day)]
    pub day: u32,
}

/// `shadelab insolation`: the line to print, the value first.
pub fn insolation(args: &InsolationArgs) -> Result<String, CliError> {
    use shadelab::shade::seasons;
    let lat = f64::from(args.lat);
    let usage = |e: seasons::SeasonsError| CliError::Usage(e.to_string());
    let q = seasons::daily_mean_insolation(lat, args.day).map_err(usage)?;
    let delta = seasons::declination_deg(args.day).map_err(usage)?;
    let noon = seasons::noon_elevation_deg(lat, args.day).map_err(usage)?;
    Ok(format!(
        "{q:.2} W/m² daily-mean insolation at latitude {lat}°, day {} (declination {delta:.2}°, noon sun elevation {noon:.2}°)",
        args.day
    ))
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Reflection model: the lecture's lambert, phong or blinn-phong
    /// (kd·max(0,N·L) + ks·(R·V)^n or ks·(N·H)^n, no π), or a physically
    /// based BRDF, the light colour read as the irradiance E:
    /// lambert-brdf (ρ/π, --albedo), phong-normalized and
    /// blinn-phong-normalized (kd/π + ks·(n+2)/2π·(R·V)^n, or
    /// ks·(n+8)/8π·(N·H)^n), blinn-phong-conserving (the exact factor, which
    /// never gains energy), oren-nayar (--albedo, --sigma), cook-torrance
    /// (--alpha, --f0), ward (kd, ks, --alpha-x, --alpha-y),
    /// retroreflective (--albedo, --retro-weight, --retro-exponent).
    #[arg(long, value_name = "MODEL", value_parser = parse::model,
          default_value_t = parse::ModelChoice::Lecture(Scene::default().model),
          help_heading = "Shading")]
    pub model: parse::ModelChoice,

    /// Albedo ρ of lambert-brdf, oren-nayar and retroreflective, 0 to 1.
    #[arg(long, value_name = "F", value_parser = parse::unit, allow_hyphen_values = true, default_value_t = 0.8,
          help_heading = "BRDF")]
    pub albedo: f32,

    /// Oren-Nayar roughness σ in radians (the facets' slope deviation), ≥ 0.
    #[arg(long, value_name = "F", value_parser = parse::coefficient, allow_hyphen_values = true, default_value_t = 0.3,
          help_heading = "BRDF")]
    pub sigma: f32,

    /// Cook-Torrance GGX α (the parameter itself, not a perceptual
    /// roughness), 1e-4 to 10.
    #[arg(long, value_name = "F", value_parser = parse::roughness, allow_hyphen_values = true, default_value_t = 0.3,
          help_heading = "BRDF")]
    pub alpha: f32,

    /// Cook-Torrance reflectance at normal incidence f0 (Schlick), 0 to 1;
    /// 1 gives F = 1.
    #[arg(long, value_name = "F", value_parser = parse::unit, allow_hyphen_values = true, default_value_t = 0.9,
          help_heading = "BRDF")]
    pub f0: f32,

    /// Ward roughness along the tangent (east on the sphere), 1e-4 to 10.
    #[arg(long, value_name = "F", value_parser = parse::roughness, allow_hyphen_values = true, default_value_t = 0.08,
          help_heading = "BRDF")]
    pub alpha_x: f32,

    /// Ward roughness along the bitangent (north), 1e-4 to 10.
    #[arg(long, value_name = "F", value_parser = parse::roughness, allow_hyphen_values = true, default_value_t = 0.3,
          help_heading = "BRDF")]
    pub alpha_y: f32,

    /// Weight w of the retroreflective lobe, 0 to 1.
    #[arg(long, value_name = "F", value_parser = parse::unit, allow_hyphen_values = true, default_value_t = 0.6,
          help_heading = "BRDF")]
    pub retro_weight: f32,

    /// Exponent m of the retroreflective lobe max(0, ωi·ωo)^m, 0 to 1e7.
    #[arg(long, value_name = "F", value_parser = parse::shininess, allow_hyphen_values = true, default_value_t = 20.0,
          help_heading = "BRDF")]
    pub retro_exponent: f32,

    /// Ambient reflection coefficient ka (finite, ≥ 0).
    #[arg(long, value_name = "F", value_parser = parse::coefficient, allow_hyphen_values = true,
          default_value_t = Material::default().ka, help_heading = "Shading")]
    pub ka: f32,

    /// Diffuse reflection coefficient kd (finite, ≥ 0).
    #[arg(long, value_name = "F", value_parser = parse::coefficient, allow_hyphen_values = true,
          default_value_t = Material::default().kd, help_heading = "Shading")]
    pub kd: f32,

    /// Specular reflection coefficient ks (finite, ≥ 0).
    #[arg(long, value_name = "F", value_parser = parse::coefficient, allow_hyphen_values = true,
          default_value_t = Material::default().ks, help_heading = "Shading")]
    pub ks: f32,

    /// Specular exponent n, 0 to 1e7 (larger: a smaller, sharper highlight).
    #[arg(long, value_name = "F", value_parser = parse::shininess, allow_hyphen_values = true,
          default_value_t = Material::default().shininess, help_heading = "Shading")]
    pub shininess: f32,

    /// Material ambient colour, linear RGB.
    #[arg(long, value_name = "R,G,B", value_parser = parse::rgb, allow_hyphen_values = true,
          default_value_t = Rgb(Material::default().ambient_color), help_heading = "Shading")]
    pub ambient_color: Rgb,

    /// Material diffuse colour, linear RGB.
    #[arg(long, value_name = "R,G,B", value_parser = parse::rgb, allow_hyphen_values = true,
          default_value_t = Rgb(Material::default().diffuse_color), help_heading = "Shading")]
    pub diffuse_color: Rgb,

    /// Material specular colour, linear RGB.
    #[arg(long, value_name = "R,G,B", value_parser = parse::rgb, allow_hyphen_values = true,
          default_value_t = Rgb(Material::default().specular_color), help_heading = "Shading")]
    pub specular_color: Rgb,

    /// Direction toward a directional light (any non-zero vector; normalised).
    /// Repeat for several lights. Without any light flag, the default scene's
    /// light: white, from the upper left in front (azimuth 135°, elevation 45°).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse::direction, allow_hyphen_values = true,
          help_heading = "Lights")]
    pub light_dir: Vec<glam::Vec3>,

    /// Light azimuth in degrees, about V from +x toward +y; needs --light-el.
    /// An alternative to --light-dir; repeat both for several lights.
    #[arg(long, value_name = "DEG", value_parser = parse::degrees, allow_hyphen_values = true,
          help_heading = "Lights")]
    pub light_az: Vec<f32>,

    /// Light elevation in degrees from the image plane (90 = head-on, along
    /// V); needs --light-az.
    #[arg(long, value_name = "DEG", value_parser = parse::degrees, allow_hyphen_values = true,
          help_heading = "Lights")]
    pub light_el: Vec<f32>,

    /// Light colour (intensity), linear RGB. None: white; one: every light;
    /// otherwise exactly one per light, in order.
    #[arg(long, value_name = "R,G,B", value_parser = parse::rgb, allow_hyphen_values = true,
          help_heading = "Lights")]
    pub light_color: Vec<Rgb>,

    /// A light of any kind, repeatable, mixed freely with --light-dir:
    /// `dir:X,Y,Z` (toward the light), `point:X,Y,Z` (its position) or
    /// `spot:X,Y,Z:DX,DY,DZ:HALF_ANGLE[:EXPONENT[:INNER]]` (position, cone
    /// axis pointing away from the light, half-angle θ in degrees, falloff
    /// exponent e, inner half-angle of a smooth edge), each optionally
    /// followed by `@R,G,B`. A spot lights where w·d > cos θ.
    #[arg(long, value_name = "SPEC", value_parser = parse::light_spec, allow_hyphen_values = true,
          help_heading = "Lights")]
    pub light: Vec<parse::LightSpec>,

    /// Point and spot lights fall off as 1/d² with the distance d.
    #[arg(long, help_heading = "Lights")]
    pub attenuation: bool,

    /// Ambient light Ia, linear RGB.
    #[arg(long, value_name = "R,G,B", value_parser = parse::rgb, allow_hyphen_values = true,
          default_value_t = Rgb(Scene::default().ambient_light), help_heading = "Lights")]
    pub ambient: Rgb,

    /// Radiance where nothing is hit, linear RGB.
    #[arg(long, value_name = "R,G,B", value_parser = parse::rgb, allow_hyphen_values = true,
          default_value_t = Rgb(Scene::default().background), help_heading = "Image")]
    pub background: Rgb,

    /// Orbit the camera: azimuth and elevation in degrees of its direction
    /// from the origin, the light's convention (0,90 = looking down -z, the
    /// default; 90,30 = from the front, above). The image's up is +y.
    #[arg(long, value_name = "AZ,EL", value_parser = parse::view, allow_hyphen_values = true,
          help_heading = "Scene")]
    pub view: Option<(f32, f32)>,

    /// Perspective projection with this vertical field of view in degrees
    /// (default: orthographic). The sphere keeps its framing; V then varies
    /// per pixel.
    #[arg(long, value_name = "FOV", value_parser = parse::fov, allow_hyphen_values = true,
          help_heading = "Scene")]
    pub perspective: Option<f32>,

    /// Scale the sphere into an ellipsoid by the model matrix diag(SX,SY,SZ).
    #[arg(long, value_name = "SX,SY,SZ", value_parser = parse::scale, allow_hyphen_values = true,
          help_heading = "Scene")]
    pub scale: Option<glam::Vec3>,

    /// How normals are transformed: inverse-transpose (the normal matrix,
    /// right) or model-matrix (the mistake the lecture warns about).
    #[arg(long, value_name = "HOW", value_parser = |s: &str| s.parse::<NormalTransform>(),
          default_value = "inverse-transpose", help_heading = "Scene")]
    pub normals: NormalTransform,

    /// The ground plane y = -1 that the sphere stands on (it casts a shadow).
    /// Widens the view to show it unless --extent is given.
    #[arg(long, help_heading = "Scene")]
    pub plane: bool,

    /// Half the side of the square the image covers at the origin (default
    /// 1.1, or 2.5 with --plane).
    #[arg(long, value_name = "F", value_parser = parse::tolerance, allow_hyphen_values = true,
          help_heading = "Scene")]
    pub extent: Option<f32>,

    /// Draw the sphere as the Earth on day N of the year (1 = 1 January): its
    /// axis tilted 23.44 degrees, a graticule every 15 degrees with the
    /// equator, tropics and polar circles marked. Without a light flag the
    /// sun shines from the left.
    #[arg(long, value_name = "N", value_parser = parse::day, help_heading = "Scene")]
    pub earth: Option<u32>,

    /// Draw a tessellated sphere with the triangle rasteriser: uv:N (N
    /// longitude segments, N/2 rings, N even) or ico:N (the icosahedron
    /// subdivided N times, 20·4^N triangles, N ≤ 8).
    #[arg(long, value_name = "uv:N|ico:N", value_parser = parse::mesh, help_heading = "Mesh")]
    pub mesh: Option<String>,

    /// Which normal a mesh is lit with: flat (face normals), gouraud
    /// (lighting at the vertices, colour interpolated) or phong (normal
    /// interpolated, lighting per pixel).
    #[arg(long, value_name = "MODE", value_parser = |s: &str| s.parse::<Shading>(),
          default_value = "phong", help_heading = "Mesh")]
    pub shading: Shading,

    /// Phong shading without renormalising the interpolated normal, to show
    /// the darkening between vertices it causes.
    #[arg(long, help_heading = "Mesh")]
    pub no_renormalize: bool,

    /// Bump-map the sphere: bumps, ridges, noise, or a PNG height map
    /// (linear grey; a path, or a name under assets/).
    #[arg(long, value_name = "NAME|FILE.png", help_heading = "Maps")]
    pub bump: Option<String>,

    /// How far the height map moves the surface, in object units, ≥ 0.
    #[arg(long, value_name = "F", value_parser = parse::coefficient, allow_hyphen_values = true,
          default_value_t = shadelab::render::texture::DEFAULT_STRENGTH, help_heading = "Maps")]
    pub bump_strength: f32,

    /// A tangent-space normal map (PNG, linear RGB, +Y up as OpenGL
    /// expects), or high-poly: the exact sphere's normals, as a map baked
    /// from the high-polygon model gives a --mesh.
    #[arg(long, value_name = "FILE.png|high-poly", help_heading = "Maps")]
    pub normal_map: Option<String>,

    /// The normal map's green channel points down (DirectX) instead of up.
    #[arg(long, help_heading = "Maps")]
    pub normal_map_y_down: bool,

    /// An albedo texture on the sphere (PNG, sRGB-encoded: decoded to linear
    /// on load), multiplying the ambient and diffuse colours.
    #[arg(long, value_name = "FILE.png", help_heading = "Maps")]
    pub texture: Option<String>,

    /// Draw a diagram instead of the scene (PNG only): gonio (the scene's
    /// model in the plane of incidence, at --theta-i), lobes (cos^n α for
    /// each --lobe-n), vectors (N, L, V, R, H for --theta-i, --theta-o),
    /// cube (--cube-angle), insolation (each --day), ptm-error (the
    /// relighting error of a polynomial texture map of the --bump patch).
    #[arg(long, value_name = "KIND", value_parser = |s: &str| s.parse::<DiagramKind>(),
          help_heading = "Diagrams")]
    pub diagram: Option<DiagramKind>,

    /// Incidence angle θi of the light from the normal, degrees in [0, 90).
    #[arg(long, value_name = "DEG", value_parser = parse::degrees, allow_hyphen_values = true,
          default_value_t = 30.0, help_heading = "Diagrams")]
    pub theta_i: f32,

    /// View angle θo from the normal (vectors), degrees in (-90, 90).
    #[arg(long, value_name = "DEG", value_parser = parse::degrees, allow_hyphen_values = true,
          default_value_t = 20.0, help_heading = "Diagrams")]
    pub theta_o: f32,

    /// The cube's rotation (cube), degrees in [0, 90).
    #[arg(long, value_name = "DEG", value_parser = parse::degrees, allow_hyphen_values = true,
          default_value_t = 60.0, help_heading = "Diagrams")]
    pub cube_angle: f32,

    /// A day of the year to plot (insolation), repeatable; default the March
    /// equinox and both solstices.
    #[arg(long, value_name = "N", value_parser = parse::day, allow_hyphen_values = true, help_heading = "Diagrams")]
    pub day: Vec<u32>,

    /// An exponent n of the lobe family (lobes), repeatable; default 1, 2,
    /// 5, 10, 50, 200.
    #[arg(long, value_name = "F", value_parser = parse::shininess, allow_hyphen_values = true, help_heading = "Diagrams")]
    pub lobe_n: Vec<f32>,

    /// Image size in pixels: W for a square, or WxH; each side 1 to 16384.
    #[arg(long, value_name = "W|WxH", value_parser = parse::size, allow_hyphen_values = true,
          default_value_t = Size { width: RenderSettings::default().width, height: RenderSettings::default().height },
          help_heading = "Image")]
    pub size: Size,

    /// Pixel value: centre (one exact sample at the pixel centre; `center`
    /// works too) or aa (the exact average over the pixel's square).
    #[arg(long, value_name = "MODE", value_parser = parse::pixel,
          default_value_t = RenderSettings::default().pixel, help_heading = "Image")]
    pub pixel: PixelMode,

    /// aa error bound: the absolute radiance error per pixel and channel
    /// (1 = white) the sampler stays under; > 0. Ignored with --pixel centre.
    #[arg(long, value_name = "F", value_parser = parse::tolerance, allow_hyphen_values = true,
          default_value_t = DEFAULT_TOLERANCE, help_heading = "Image")]
    pub tolerance: f32,

    /// Output file; the extension picks the format: .png (8-bit sRGB),
    /// .pfm or .exr (linear float). Required unless --repeat is given.
    #[arg(
        long,
        value_name = "FILE",
        allow_hyphen_values = true,
        help_heading = "Output"
    )]
    pub out: Option<PathBuf>,

    /// Render a lesson's step instead of flags' scene (with --step): its
    /// scene, diagram, compare panels side by side, or question figure.
    /// The step brings its own scene: only --step, --choice, --student,
    /// --lessons, --size, --pixel, --tolerance, --out and --repeat apply.
    #[arg(long, value_name = "ID", help_heading = "Lessons")]
    pub lesson: Option<String>,

    /// The step of --lesson, counting from 0 (see `shadelab lessons`).
    #[arg(long, value_name = "N", help_heading = "Lessons")]
    pub step: Option<usize>,

    /// A question step's choice figure, A to F.
    #[arg(long, value_name = "A-F", value_parser = course::parse_choice, help_heading = "Lessons")]
    pub choice: Option<char>,

    /// The student whose instance of a parameterised question is drawn.
    #[arg(
        long,
        value_name = "ID",
        default_value = "instructor",
        help_heading = "Lessons"
    )]
    pub student: String,

    /// Read the course from this folder instead of the built-in one.
    #[arg(long, value_name = "DIR", help_heading = "Lessons")]
    pub lessons: Option<PathBuf>,

    /// Time the renderer: render N + 1 frames from scratch (the first is a
    /// warm-up, not counted) and print `median … ms, min … ms, max … ms over
    /// N frames` (render time only, no encoding). With --lesson, each frame
    /// is the whole step (its scenes built, its panels rendered and laid
    /// out). With --out, also writes the last frame, silently.
    #[arg(long, value_name = "N", value_parser = parse::repeat, allow_hyphen_values = true,
          help_heading = "Output")]
    pub repeat: Option<u64>,

    /// The flags given on the command line (not from defaults), as
    /// `--name`: what `--lesson` checks the others against.
    #[arg(skip)]
    pub given: Vec<String>,
}

impl RenderArgs {
    /// Whether `flag` (`--name`) was given on the command line.
    fn gave(&self, flag: &str) -> bool {
        self.given.iter().any(|f| f == flag)
    }
}

/// The flags that apply to a lesson's step: the step brings its own scene,
/// camera and lights, so every other render flag would be ignored.
const LESSON_FLAGS: [&str; 10] = [
    "--lesson",
    "--step",
    "--choice",
    "--student",
    "--lessons",
    "--size",
    "--pixel",
    "--tolerance",
    "--out",
    "--repeat",
];

/// The flags that only mean something with `--lesson`.
const LESSON_ONLY_FLAGS: [&str; 4] = ["--step", "--choice", "--student", "--lessons"];

/// The flags of `cmd` that `matches` has from the command line (not from
/// a default), as `--name`; argument groups are not flags.
fn given_flags(cmd: &clap::Command, matches: &clap::ArgMatches) -> Vec<String> {
    cmd.get_arguments()
        .filter(|a| {
            matches.value_source(a.get_id().as_str())
                == Some(clap::parser::ValueSource::CommandLine)
        })
        .filter_map(|a| a.get_long().map(|l| format!("--{l}")))
        .collect()
}

/// The diagram flags and the diagrams that read them.
const DIAGRAM_FLAGS: [(&str, &[DiagramKind]); 5] = [
    ("--theta-i", &[DiagramKind::Gonio, DiagramKind::Vectors]),
    ("--theta-o", &[DiagramKind::Vectors]),
    ("--cube-angle", &[DiagramKind::Cube]),
    ("--day", &[DiagramKind::Insolation]),
    ("--lobe-n", &[DiagramKind::Lobes]),
];

/// Refuses render flags that the choice of `--lesson` or `--diagram` (or
/// their absence) would leave unused, rather than ignore them.
fn check_unused_flags(args: &RenderArgs) -> Result<(), CliError> {
    if args.lesson.is_some() {
        if let Some(f) = args
            .given
            .iter()
            .find(|f| !LESSON_FLAGS.contains(&f.as_str()))
        {
            return Err(CliError::Usage(format!(
                "{f}: a lesson's step brings its own scene, camera and lights; with --lesson only {} apply",
                LESSON_FLAGS[1..].join(", ")
            )));
        }
    } else if let Some(f) = args
        .given
        .iter()
        .find(|f| LESSON_ONLY_FLAGS.contains(&f.as_str()))
    {
        return Err(CliError::Usage(format!(
            "{f}: applies to a lesson's step; give --lesson ID too (see `shadelab lessons`)"
        )));
    }
    for (flag, kinds) in DIAGRAM_FLAGS {
        if args.gave(flag) && !args.diagram.is_some_and(|d| kinds.contains(&d)) {
            let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
            return Err(CliError::Usage(format!(
                "{flag}: is read by --diagram {} only; {}",
                names.join(" or --diagram "),
                match args.diagram {
                    Some(d) => format!("the {} diagram does not use it", d.name()),
                    None => "give --diagram too, or leave it out".to_string(),
                }
            )));
        }
    }
    if let Some((flag, needs)) = modifiers(args)
        .into_iter()
        .find_map(|(flag, needs)| needs.filter(|_| args.gave(flag)).map(|n| (flag, n)))
    {
        return Err(CliError::Usage(format!(
            "{flag}: modifies {needs}, which is not given; give it too, or leave {flag} out"
        )));
    }
    Ok(())
}

/// The flags that modify another, each with what it needs where `args`
/// lack that (`None` where they have it).
fn modifiers(args: &RenderArgs) -> [(&'static str, Option<&'static str>); 12] {
    let brdf = match args.model {
        parse::ModelChoice::Brdf(name) => name,
        parse::ModelChoice::Lecture(_) => "",
    };
    let unless = |have: bool, needs: &'static str| (!have).then_some(needs);
    let albedo = ["lambert-brdf", "oren-nayar", "retroreflective"].contains(&brdf);
    let phong_mesh = args.mesh.is_some() && args.shading == Shading::Phong;
    [
        ("--bump-strength", unless(args.bump.is_some(), "--bump")),
        (
            "--normal-map-y-down",
            unless(args.normal_map.is_some(), "--normal-map"),
        ),
        ("--shading", unless(args.mesh.is_some(), "--mesh")),
        (
            "--no-renormalize",
            unless(phong_mesh, "a --mesh with --shading phong"),
        ),
        (
            "--albedo",
            unless(
                albedo,
                "--model lambert-brdf, oren-nayar or retroreflective",
            ),
        ),
        (
            "--sigma",
            unless(brdf == "oren-nayar", "--model oren-nayar"),
        ),
        (
            "--alpha",
            unless(brdf == "cook-torrance", "--model cook-torrance"),
        ),
        (
            "--f0",
            unless(brdf == "cook-torrance", "--model cook-torrance"),
        ),
        ("--alpha-x", unless(brdf == "ward", "--model ward")),
        ("--alpha-y", unless(brdf == "ward", "--model ward")),
        (
            "--retro-weight",
            unless(brdf == "retroreflective", "--model retroreflective"),
        ),
        (
            "--retro-exponent",
            unless(brdf == "retroreflective", "--model retroreflective"),
        ),
    ]
}

/// A failure, with the message shown after `error: `.
#[derive(Debug, PartialEq, Eq)]
pub enum CliError {
    /// Bad usage or a bad value: exit code 2.
    Usage(String),
    /// Reading or writing failed: exit code 1.
    Io(String),
}

impl CliError {
    fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Io(_) => 1,
        }
    }

    fn message(&self) -> &str {
        match self {
            CliError::Usage(m) | CliError::Io(m) => m,
        }
    }
}

/// Everything a render needs, checked.
#[derive(Debug)]
pub struct Plan {
    pub scene: Scene,
    pub settings: RenderSettings,
    pub out: Option<PathBuf>,
    pub repeat: Option<u64>,
}

/// The lights the flags ask for: from `--light-dir`, from `--light-az` and
/// `--light-el` pairs, or the default scene's; then coloured.
pub fn lights(args: &RenderArgs) -> Result<Vec<Light>, CliError> {
    let usage = |m: String| Err(CliError::Usage(m));
    let (az, el) = (&args.light_az, &args.light_el);
    let by_angles = !az.is_empty() || !el.is_empty();
    if !args.light_dir.is_empty() && by_angles {
        let other = if az.is_empty() {
            "--light-el"
        } else {
            "--light-az"
        };
        return usage(format!(
            "{other}: cannot be combined with --light-dir; give lights either as X,Y,Z directions or as azimuth/elevation pairs"
        ));
    }
    if az.len() != el.len() {
        return usage(match (az.len(), el.len()) {
            (_, 0) => "--light-az: needs --light-el too (the elevation in degrees)".to_string(),
            (0, _) => "--light-el: needs --light-az too (the azimuth in degrees)".to_string(),
            (a, e) => format!(
                "--light-az: expected one --light-el per --light-az, got {a} azimuths and {e} elevations"
            ),
        });
    }
    let mut lights: Vec<Light> = if !args.light_dir.is_empty() {
        args.light_dir
            .iter()
            .map(|&direction| Light::Directional {
                direction,
                color: glam::Vec3::ONE,
            })
            .collect()
    } else if !az.is_empty() {
        az.iter()
            .zip(el)
            .map(|(&a, &e)| Light::from_az_el(a, e, glam::Vec3::ONE))
            .collect()
    } else if args.light.is_empty() {
        if args.earth.is_some() {
            vec![Light::from_az_el(180.0, 15.0, glam::Vec3::ONE)]
        } else {
            Scene::default().lights
        }
    } else {
        Vec::new()
    };
    lights.extend(args.light.iter().map(|spec| spec.light));
    match args.light_color.as_slice() {
        [] => {}
        [one] => lights.iter_mut().for_each(|l| l.set_color(one.0)),
        many if many.len() == lights.len() => {
            for (l, c) in lights.iter_mut().zip(many) {
                l.set_color(c.0);
            }
        }
        many => {
            let default = if args.light_dir.is_empty() && az.is_empty() {
                ", the default scene's"
            } else {
                ""
            };
            return usage(format!(
                "--light-color: expected none (white), one (for every light) or one per light ({}{default}), got {}",
                lights.len(),
                many.len()
            ));
        }
    }
    // A spec's own `@R,G,B` has the last word.
    let first_spec = lights.len() - args.light.len();
    for (l, spec) in lights[first_spec..].iter_mut().zip(&args.light) {
        if let Some(c) = spec.color {
            l.set_color(c);
        }
    }
    Ok(lights)
}

/// Checks the flags together and builds the scene and settings. Pure: touches
/// no file.
pub fn plan(args: &RenderArgs) -> Result<Plan, CliError> {
    let scene = Scene {
        material: Material {
            ka: args.ka,
            kd: args.kd,
            ks: args.ks,
            shininess: args.shininess,
            ambient_color: args.ambient_color.0,
            diffuse_color: args.diffuse_color.0,
            specular_color: args.specular_color.0,
        },
        model: match args.model {
            parse::ModelChoice::Lecture(m) => m,
            parse::ModelChoice::Brdf(_) => Scene::default().model,
        },
        brdf: brdf(args)?,
        lights: lights(args)?,
        ambient_light: args.ambient.0,
        background: args.background.0,
        camera: Camera {
            view_az: args.view.map_or(Camera::default().view_az, |v| v.0),
            view_el: args.view.map_or(Camera::default().view_el, |v| v.1),
            fov_deg: args.perspective,
            extent: args.extent.unwrap_or(if args.plane {
                2.5
            } else {
                Camera::default().extent
            }),
        },
        object: Object {
            scale: args.scale.unwrap_or(glam::Vec3::ONE),
            normals: args.normals,
            earth_day: args.earth,
            mesh: args.mesh.as_ref().map(|m| MeshSpec {
                mesh: m.clone(),
                shading: args.shading,
                renormalize: !args.no_renormalize,
            }),
            bump: args.bump.as_ref().map(|b| BumpSpec {
                source: b.clone(),
                strength: args.bump_strength,
            }),
            texture: args.texture.clone(),
            normal_map: args.normal_map.as_ref().map(|f| NormalMapSpec {
                file: f.clone(),
                y_down: args.normal_map_y_down,
            }),
        },
        plane: args.plane,
        attenuation: args.attenuation,
    };
    let settings = RenderSettings {
        width: args.size.width,
        height: args.size.height,
        pixel: args.pixel,
        tolerance: args.tolerance,
    };
    // The parsers already enforce all of this; the library has the last word.
    scene.validate().map_err(|e| match &scene.brdf {
        Some(b) => CliError::Usage(format!("--model {}: {e}", b.name())),
        None => CliError::Usage(e),
    })?;
    shadelab::render::check_assets(&scene).map_err(|e| {
        let flag = if e.contains("mesh") || e.contains("uv:") || e.contains("ico:") {
            "--mesh"
        } else if args
            .normal_map
            .as_ref()
            .is_some_and(|f| e.contains(f.as_str()))
        {
            "--normal-map"
        } else if args
            .texture
            .as_ref()
            .is_some_and(|f| e.contains(f.as_str()))
        {
            "--texture"
        } else {
            "--bump"
        };
        CliError::Usage(format!("{flag}: {e}"))
    })?;
    if args.diagram.is_some() {
        check_diagram_args(args)?;
    }
    settings.validate().map_err(CliError::Usage)?;
    match (&args.out, args.repeat) {
        (None, None) => {
            return Err(CliError::Usage(
                "--out: required unless --repeat is given; expected a file name ending in .png, .pfm or .exr"
                    .to_string(),
            ));
        }
        (Some(out), _) if FilmFormat::from_path(out).is_none() => {
            let e = FilmError::UnknownFormat(out.display().to_string());
            return Err(CliError::Usage(format!("--out: {e}")));
        }
        _ => {}
    }
    Ok(Plan {
        scene,
        settings,
        out: args.out.clone(),
        repeat: args.repeat,
    })
}

/// The BRDF `--model` names, with its parameters from their flags (Ward
/// and the normalised lobes take kd, ks and the shininess).
fn brdf(args: &RenderArgs) -> Result<Option<Brdf>, CliError> {
    let parse::ModelChoice::Brdf(name) = args.model else {
        return Ok(None);
    };
    let (kd, ks, shininess) = (args.kd, args.ks, args.shininess);
    let b = match name {
        "lambert-brdf" => Brdf::LambertBrdf {
            albedo: args.albedo,
        },
        "phong-normalized" => Brdf::PhongNormalized { kd, ks, shininess },
        "blinn-phong-normalized" => Brdf::BlinnPhongNormalized { kd, ks, shininess },
        "blinn-phong-conserving" => Brdf::BlinnPhongConserving { kd, ks, shininess },
        "oren-nayar" => Brdf::OrenNayar {
            albedo: args.albedo,
            sigma: args.sigma,
        },
        "cook-torrance" => Brdf::CookTorrance {
            alpha: args.alpha,
            f0: args.f0,
        },
        "ward" => Brdf::Ward {
            rho_d: kd,
            rho_s: ks,
            alpha_x: args.alpha_x,
            alpha_y: args.alpha_y,
        },
        "retroreflective" => Brdf::Retroreflective {
            albedo: args.albedo,
            weight: args.retro_weight,
            exponent: args.retro_exponent,
        },
        other => {
            return Err(CliError::Usage(format!("--model: no BRDF named '{other}'")));
        }
    };
    Ok(Some(b))
}

/// The diagram flags' ranges, and PNG output.
fn check_diagram_args(args: &RenderArgs) -> Result<(), CliError> {
    let usage = |m: &str| Err(CliError::Usage(m.to_string()));
    if !(0.0..90.0).contains(&args.theta_i) {
        return usage(
            "--theta-i: expected an incidence angle from 0 up to (not including) 90 degrees",
        );
    }
    if !(args.theta_o > -90.0 && args.theta_o < 90.0) {
        return usage("--theta-o: expected a view angle strictly between -90 and 90 degrees");
    }
    if !(0.0..90.0).contains(&args.cube_angle) {
        return usage("--cube-angle: expected a rotation from 0 up to (not including) 90 degrees");
    }
    if args.lobe_n.len() > 12 {
        return usage("--lobe-n: expected at most 12 exponents");
    }
    if let Some(out) = &args.out
        && FilmFormat::from_path(out) != Some(FilmFormat::Png)
    {
        return usage("--out: a diagram is written as PNG; expected a file name ending in .png");
    }
    if args.repeat.is_some() {
        return usage("--repeat: times the renderer, not diagrams; leave it out with --diagram");
    }
    Ok(())
}

/// The diagram the flags ask for.
fn diagram_request(args: &RenderArgs, kind: DiagramKind) -> DiagramRequest {
    let mut req = DiagramRequest {
        kind,
        theta_i_deg: f64::from(args.theta_i),
        theta_o_deg: f64::from(args.theta_o),
        angle_deg: f64::from(args.cube_angle),
        ..DiagramRequest::default()
    };
    if !args.day.is_empty() {
        req.days.clone_from(&args.day);
    }
    if !args.lobe_n.is_empty() {
        req.exponents = args.lobe_n.iter().map(|&n| f64::from(n)).collect();
    }
    req
}

/// Fails early, before a long render, when `path` cannot be written. Leaves
/// an existing file untouched and creates no file that was not there.
fn probe_writable(path: &Path) -> Result<(), CliError> {
    let io =
        |e: std::io::Error| CliError::Io(format!("--out: cannot write '{}': {e}", path.display()));
    match std::fs::OpenOptions::new().write(true).open(path) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
                .map_err(io)?;
            let _ = std::fs::remove_file(path);
            Ok(())
        }
        Err(e) => Err(io(e)),
    }
}

fn write_film(film: &Film, path: &Path) -> Result<(), CliError> {
    film.write(path).map_err(|e| match e {
        FilmError::UnknownFormat(_) => CliError::Usage(format!("--out: {e}")),
        FilmError::Io { .. } | FilmError::Encode { .. } => CliError::Io(format!("--out: {e}")),
    })
}

/// Prints a line on stdout; a closed pipe is not worth a panic.
fn say(line: &str) {
    let _ = writeln!(std::io::stdout(), "{line}");
}

/// `shadelab render --lesson`: the step's image.
fn render_lesson(args: &RenderArgs, id: &str) -> Result<String, CliError> {
    let step = args.step.ok_or_else(|| {
        CliError::Usage("--step: required with --lesson (see `shadelab lessons`)".into())
    })?;
    let out = args.out.as_ref();
    if out.is_none() && args.repeat.is_none() {
        return Err(CliError::Usage(
            "--out: required with --lesson unless --repeat is given; expected a file name ending in .png, .pfm or .exr"
                .into(),
        ));
    }
    if let Some(out) = out {
        if FilmFormat::from_path(out).is_none() {
            let e = FilmError::UnknownFormat(out.display().to_string());
            return Err(CliError::Usage(format!("--out: {e}")));
        }
        probe_writable(out)?;
    }
    let c = course::course(args.lessons.as_ref())?;
    let settings = RenderSettings {
        width: args.size.width,
        height: args.size.height,
        pixel: args.pixel,
        tolerance: args.tolerance,
    };
    let render = || course::render_step(&c, id, step, args.choice, &args.student, &settings);
    let (film, line) = if let Some(n) = args.repeat {
        // Each frame is the step from scratch: its scenes built, their maps
        // loaded, every panel rendered and laid out (as the command renders
        // it once), without encoding.
        let mut times = Vec::new();
        let mut film = render()?;
        for _ in 0..n {
            let start = Instant::now();
            film = render()?;
            times.push(start.elapsed());
        }
        let line = timing::summarize(&times)
            .expect("n ≥ 1 frames are timed")
            .to_string();
        (film, line)
    } else {
        let film = render()?;
        let line = format!(
            "wrote {} ({}×{}, lesson {id}, step {step})",
            out.map(|o| o.display().to_string()).unwrap_or_default(),
            film.width(),
            film.height()
        );
        (film, line)
    };
    if let Some(out) = out {
        write_film(&film, out)?;
    }
    Ok(line)
}

/// `shadelab render`: returns the line to print on success.
pub fn render(args: &RenderArgs) -> Result<String, CliError> {
    check_unused_flags(args)?;
    if let Some(id) = &args.lesson {
        return render_lesson(args, id);
    }
    let plan = plan(args)?;
    if let Some(out) = &plan.out {
        probe_writable(out)?;
    }
    let (w, h) = (plan.settings.width, plan.settings.height);
    if let (Some(kind), Some(out)) = (args.diagram, &plan.out) {
        let req = diagram_request(args, kind);
        let too_big = |_| CliError::Usage(format!("--size: {w}x{h} is too large for a diagram"));
        let (wu, hu) = (
            u32::try_from(w).map_err(too_big)?,
            u32::try_from(h).map_err(too_big)?,
        );
        let pixmap = shadelab::render::slides::draw(&req, &plan.scene, wu, hu)
            .map_err(|e| CliError::Usage(format!("--diagram {}: {e}", kind.name())))?;
        pixmap
            .save_png(out)
            .map_err(|e| CliError::Io(format!("--out: cannot write '{}': {e}", out.display())))?;
        return Ok(format!(
            "wrote {} ({w}×{h}, {} diagram)",
            out.display(),
            kind.name()
        ));
    }
    let mut renderer = Renderer::new();
    let mut film = Film::new(w, h);
    let line = if let Some(n) = plan.repeat {
        let mut times = Vec::new();
        for frame in 0..=n {
            renderer.invalidate();
            let start = Instant::now();
            renderer.render_into(&plan.scene, &plan.settings, &mut film);
            let elapsed = start.elapsed();
            if frame > 0 {
                times.push(elapsed);
            }
        }
        timing::summarize(&times)
            .expect("n ≥ 1 frames are timed")
            .to_string()
    } else {
        renderer.render_into(&plan.scene, &plan.settings, &mut film);
        let out = plan
            .out
            .as_deref()
            .expect("plan requires --out without --repeat");
        format!("wrote {} ({w}×{h}, {})", out.display(), plan.settings.pixel)
    };
    if let Some(out) = &plan.out {
        write_film(&film, out)?;
    }
    Ok(line)
}

/// Joins a clap message into one line: value errors become
/// `--flag: <parser's message>`; other errors keep their message and tip but
/// drop the usage block.
fn one_line(err: &clap::Error) -> String {
    if err.kind() == ErrorKind::ValueValidation
        && let (Some(ContextValue::String(arg)), Some(source)) = (
            err.get(ContextKind::InvalidArg),
            std::error::Error::source(err),
        )
    {
        let flag = arg.split_whitespace().next().unwrap_or(arg);
        return format!("{flag}: {source}");
    }
    let text = err.render().to_string();
    let mut line = String::new();
    for part in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if part.starts_with("Usage:") || part.starts_with("For more information") {
            break;
        }
        if !line.is_empty() {
            line.push_str(if line.ends_with(':') { " " } else { "; " });
        }
        line.push_str(part);
    }
    let line = line
        .strip_prefix("error:")
        .map_or(line.as_str(), str::trim_start);
    format!("{line}; see --help")
}

fn fail(message: &str, code: u8) -> ExitCode {
    let message = message.replace(['\n', '\r'], " ");
    let _ = writeln!(std::io::stderr(), "error: {message}");
    ExitCode::from(code)
}

/// The program.
pub fn main() -> ExitCode {
    let cmd = Cli::command();
    let parsed = cmd
        .clone()
        .try_get_matches()
        .and_then(|m| Ok((Cli::from_arg_matches(&m)?, m)));
    let cli = match parsed {
        Ok((mut cli, matches)) => {
            if let (Some(Command::Render(args)), Some(("render", sub)), Some(render_cmd)) = (
                &mut cli.command,
                matches.subcommand(),
                cmd.find_subcommand("render"),
            ) {
                args.given = given_flags(render_cmd, sub);
            }
            cli
        }
        Err(err) => {
            return match err.kind() {
                ErrorKind::DisplayHelp
                | ErrorKind::DisplayVersion
                | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    let _ = err.print();
                    ExitCode::from(u8::try_from(err.exit_code()).unwrap_or(2))
                }
                _ => fail(&one_line(&err), 2),
            };
        }
    };
    match cli.command {
        None => match launch(&cli.launch, &cli.window) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(e.message(), e.exit_code()),
        },
        Some(Command::Tui(args)) => match tui(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(e.message(), e.exit_code()),
        },
        Some(Command::Report(args)) => match report::report(&args) {
            Ok(text) => {
                say(&text);
                ExitCode::SUCCESS
            }
            Err(e) => fail(e.message(), e.exit_code()),
        },
        Some(Command::Exam(args)) => match report::exam(&args) {
            Ok(line) => {
                say(&line);
                ExitCode::SUCCESS
            }
            Err(e) => fail(e.message(), e.exit_code()),
        },
        Some(Command::Export(args)) => match export(&args) {
            Ok(line) => {
                say(&line);
                ExitCode::SUCCESS
            }
            Err(e) => fail(e.message(), e.exit_code()),
        },
        Some(Command::Insolation(args)) => match insolation(&args) {
            Ok(line) => {
                say(&line);
                ExitCode::SUCCESS
            }
            Err(e) => fail(e.message(), e.exit_code()),
        },
        Some(Command::Check(args)) => {
            let (report, ok) = course::check(&args);
            say(&report);
            if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Some(Command::Lessons(args)) => match course::lessons(&args) {
            Ok(text) => {
                say(&text);
                ExitCode::SUCCESS
            }
            Err(e) => fail(e.message(), e.exit_code()),
        },
        Some(Command::Bench(args)) => match bench::bench(&args) {
            Ok(text) => {
                say(&text);
                ExitCode::SUCCESS
            }
            Err(e) => fail(e.message(), e.exit_code()),
        },
        Some(Command::Render(args)) => match render(&args) {
            Ok(line) => {
                say(&line);
                ExitCode::SUCCESS
            }
            Err(e) => fail(e.message(), e.exit_code()),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(line: &[&str]) -> Result<RenderArgs, clap::Error> {
        let mut argv = vec!["shadelab", "render"];
        argv.extend_from_slice(line);
        Cli::try_parse_from(argv).map(|c| match c.command {
            Some(Command::Render(a)) => *a,
            _ => panic!("not the render subcommand"),
        })
    }

    fn plan_of(line: &[&str]) -> Result<Plan, CliError> {
        plan(&args(line).expect("parses"))
    }

    fn usage_of(line: &[&str]) -> String {
        match plan_of(line) {
            Err(CliError::Usage(m)) => m,
            other => panic!("expected a usage error for {line:?}, got {other:?}"),
        }
    }

    fn clap_line(line: &[&str]) -> String {
        one_line(&args(line).expect_err("should not parse"))
    }

    #[test]
    fn clap_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn defaults_are_the_librarys() {
        let p = plan_of(&["--out", "x.png"]).unwrap();
        assert_eq!(p.scene, Scene::default());
        assert_eq!(p.settings, RenderSettings::default());
        assert_eq!(p.repeat, None);
    }

    #[test]
    fn flags_reach_the_scene() {
        let p = plan_of(&[
            "--model",
            "phong",
            "--ka",
            "0.2",
            "--kd",
            "0.3",
            "--ks",
            "0.4",
            "--shininess",
            "7",
            "--ambient",
            "0.5,0.5,0.5",
            "--ambient-color",
            "1,0,0",
            "--diffuse-color",
            "0,1,0",
            "--specular-color",
            "0,0,1",
            "--background",
            "0.1,0.2,0.3",
            "--size",
            "64x48",
            "--pixel",
            "center",
            "--tolerance",
            "1e-3",
            "--out",
            "x.pfm",
        ])
        .unwrap();
        let m = p.scene.material;
        assert_eq!((m.ka, m.kd, m.ks, m.shininess), (0.2, 0.3, 0.4, 7.0));
        assert_eq!(m.ambient_color, glam::Vec3::X);
        assert_eq!(m.diffuse_color, glam::Vec3::Y);
        assert_eq!(m.specular_color, glam::Vec3::Z);
        assert_eq!(p.scene.model, shadelab::Model::Phong);
        assert_eq!(p.scene.ambient_light, glam::Vec3::splat(0.5));
        assert_eq!(p.scene.background, glam::Vec3::new(0.1, 0.2, 0.3));
        assert_eq!((p.settings.width, p.settings.height), (64, 48));
        assert_eq!(p.settings.pixel, PixelMode::Centre);
        assert_eq!(p.settings.tolerance, 1e-3);
    }

    #[test]
    fn lights_and_colours() {
        let p = plan_of(&[
            "--light-dir",
            "-1,1,1",
            "--light-dir=0,0,2",
            "--out",
            "x.png",
        ])
        .unwrap();
        assert_eq!(p.scene.lights.len(), 2);
        assert!(p.scene.lights.iter().all(|l| l.color() == glam::Vec3::ONE));
        assert_eq!(
            p.scene.lights[1],
            Light::Directional {
                direction: glam::Vec3::Z,
                color: glam::Vec3::ONE
            }
        );
        let p = plan_of(&[
            "--light-dir",
            "1,0,1",
            "--light-dir",
            "-1,0,1",
            "--light-color",
            "1,0,0",
            "--light-color",
            "0,0,1",
            "--out",
            "x.png",
        ])
        .unwrap();
        assert_eq!(p.scene.lights[0].color(), glam::Vec3::X);
        assert_eq!(p.scene.lights[1].color(), glam::Vec3::Z);
        let p = plan_of(&[
            "--light-az",
            "10",
            "--light-el",
            "20",
            "--light-az",
            "-30",
            "--light-el",
            "40",
            "--light-color",
            "2,2,2",
            "--out",
            "x.png",
        ])
        .unwrap();
        assert_eq!(
            p.scene.lights,
            vec![
                Light::from_az_el(10.0, 20.0, glam::Vec3::splat(2.0)),
                Light::from_az_el(-30.0, 40.0, glam::Vec3::splat(2.0)),
            ]
        );
        // One colour recolours the default light.
        let p = plan_of(&["--light-color", "0.5,0.5,0.5", "--out", "x.png"]).unwrap();
        let mut expected = Scene::default().lights;
        expected[0].set_color(glam::Vec3::splat(0.5));
        assert_eq!(p.scene.lights, expected);
    }

    #[test]
    fn light_flag_combinations() {
        assert!(
            usage_of(&["--light-az", "10", "--out", "x.png"])
                .starts_with("--light-az: needs --light-el")
        );
        assert!(
            usage_of(&["--light-el", "10", "--out", "x.png"])
                .starts_with("--light-el: needs --light-az")
        );
        assert!(
            usage_of(&[
                "--light-az",
                "1",
                "--light-az",
                "2",
                "--light-el",
                "3",
                "--out",
                "x.png"
            ])
            .contains("got 2 azimuths and 1 elevations")
        );
        assert!(
            usage_of(&[
                "--light-dir",
                "0,0,1",
                "--light-az",
                "1",
                "--light-el",
                "2",
                "--out",
                "x.png"
            ])
            .starts_with("--light-az: cannot be combined with --light-dir")
        );
        let m = usage_of(&[
            "--light-dir",
            "0,0,1",
            "--light-dir",
            "1,0,0",
            "--light-color",
            "1,1,1",
            "--light-color",
            "1,1,1",
            "--light-color",
            "1,1,1",
            "--out",
            "x.png",
        ]);
        assert!(
            m.starts_with("--light-color: ") && m.contains("(2), got 3"),
            "{m}"
        );
        assert!(
            usage_of(&[
                "--light-color",
                "1,1,1",
                "--light-color",
                "1,1,1",
                "--out",
                "x.png"
            ])
            .contains("(1, the default scene's), got 2")
        );
    }

    #[test]
    fn out_is_required_and_needs_a_known_extension() {
        assert!(usage_of(&[]).starts_with("--out: required unless --repeat"));
        assert!(plan_of(&["--repeat", "3"]).is_ok());
        let m = usage_of(&["--out", "x.jpg"]);
        assert!(
            m.starts_with("--out: ") && m.contains("x.jpg") && m.contains(".png"),
            "{m}"
        );
        assert!(usage_of(&["--out", "noext"]).starts_with("--out: "));
        assert!(usage_of(&["--repeat", "2", "--out", "x.tif"]).starts_with("--out: "));
        assert!(
            plan_of(&["--out", "X.PNG"]).is_ok(),
            "extensions are case-insensitive"
        );
    }

    #[test]
    fn value_errors_name_the_flag_on_one_line() {
        assert_eq!(
            clap_line(&["--light-dir", "0,0,0"]),
            "--light-dir: expected a non-zero direction X,Y,Z, got '0,0,0'"
        );
        assert_eq!(
            clap_line(&["--ka", "nan"]),
            "--ka: expected a finite number from 0 to 1e7, got 'nan'"
        );
        assert_eq!(
            clap_line(&["--ks", "-1"]),
            "--ks: expected a finite number from 0 to 1e7, got '-1'"
        );
        assert!(clap_line(&["--size", "0"]).starts_with("--size: expected W or WxH"));
        assert!(clap_line(&["--model", "gouraud"]).starts_with("--model: expected lambert"));
        assert!(clap_line(&["--ambient", "1,2"]).starts_with("--ambient: expected a colour R,G,B"));
        assert!(clap_line(&["--repeat", "0"]).starts_with("--repeat: "));
    }

    #[test]
    fn other_clap_errors_are_one_line_too() {
        for line in [&["--kz", "1"][..], &["--ka"], &["stray"]] {
            let m = clap_line(line);
            assert!(!m.contains('\n') && !m.starts_with("error"), "{m}");
            assert!(m.ends_with("; see --help"), "{m}");
        }
        assert!(clap_line(&["--kz", "1"]).contains("'--kz'"));
        assert!(clap_line(&["--ka"]).contains("--ka"));
    }
}
