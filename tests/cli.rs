//! The `shadelab render` command line, run as a user runs it: the built
//! binary in a temporary directory. Images stay small (≤ 128²) so these tests
//! are fast whatever the renderer does.

use shadelab::render::Film;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn run_in(dir: &Path, args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_shadelab"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temp dir")
}

/// Runs `shadelab render <args>` and insists it succeeds.
fn render_ok(dir: &Path, args: &[&str]) -> Run {
    let mut argv = vec!["render"];
    argv.extend_from_slice(args);
    let r = run_in(dir, &argv);
    assert_eq!(r.code, Some(0), "{args:?} failed: {}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    r
}

/// Renders to `name` in `dir` and returns the file's bytes.
fn render_file(dir: &Path, name: &str, args: &[&str]) -> Vec<u8> {
    let mut argv = args.to_vec();
    argv.extend_from_slice(&["--out", name]);
    let r = render_ok(dir, &argv);
    let line = r.stdout.trim_end();
    assert!(line.starts_with(&format!("wrote {name} (")), "{line}");
    assert_eq!(r.stdout.lines().count(), 1, "{}", r.stdout);
    std::fs::read(dir.join(name)).expect("the file was written")
}

fn pfm(dir: &Path, args: &[&str]) -> Vec<u8> {
    render_file(dir, "x.pfm", args)
}

fn brightness(p: [f32; 3]) -> f32 {
    p.iter().sum()
}

#[test]
fn png_renders_and_decodes() {
    let dir = tempdir();
    let r = render_ok(dir.path(), &["--size", "64", "--out", "sphere.png"]);
    assert_eq!(r.stdout, "wrote sphere.png (64×64, aa)\n");
    let img = image::open(dir.path().join("sphere.png"))
        .expect("decodes")
        .to_rgb8();
    assert_eq!(img.dimensions(), (64, 64));
    let centre: u32 = img.get_pixel(32, 32).0.iter().map(|&c| u32::from(c)).sum();
    let corner: u32 = img.get_pixel(0, 0).0.iter().map(|&c| u32::from(c)).sum();
    assert!(centre > corner, "centre {centre} vs corner {corner}");
    assert_eq!(corner, 0, "the default background is black");
}

#[test]
fn pfm_has_its_header_and_length() {
    let dir = tempdir();
    let bytes = pfm(dir.path(), &["--size", "64x48", "--pixel", "centre"]);
    let header = b"PF\n64 48\n-1\n";
    assert!(
        bytes.starts_with(header),
        "{:?}",
        &bytes[..16.min(bytes.len())]
    );
    assert_eq!(bytes.len(), header.len() + 64 * 48 * 3 * 4);
    let film = Film::from_pfm(&bytes).expect("a valid PFM");
    assert!(brightness(film.get(32, 24)) > brightness(film.get(0, 0)));
}

#[test]
fn exr_renders_and_decodes() {
    let dir = tempdir();
    render_file(dir.path(), "sphere.exr", &["--size", "40x30"]);
    let img = image::open(dir.path().join("sphere.exr"))
        .expect("decodes")
        .to_rgb32f();
    assert_eq!(img.dimensions(), (40, 30));
    assert!(brightness(img.get_pixel(20, 15).0) > brightness(img.get_pixel(0, 0).0));
}

#[test]
fn size_w_by_h() {
    let dir = tempdir();
    let r = render_ok(
        dir.path(),
        &["--size", "64x48", "--pixel", "center", "--out", "s.png"],
    );
    assert_eq!(r.stdout, "wrote s.png (64×48, centre)\n");
    let img = image::open(dir.path().join("s.png")).unwrap();
    assert_eq!((img.width(), img.height()), (64, 48));
}

#[test]
fn every_shading_flag_is_accepted() {
    let dir = tempdir();
    let args = [
        "--model",
        "phong",
        "--ka",
        "0.2",
        "--kd",
        "0.6",
        "--ks",
        "0.8",
        "--shininess",
        "100",
        "--ambient",
        "0.5,0.5,0.5",
        "--ambient-color",
        "1,0,0",
        "--diffuse-color",
        "0,1,0",
        "--specular-color",
        "1,1,1",
        "--background",
        "0.1,0.1,0.1",
        "--size",
        "32",
        "--tolerance",
        "1e-3",
    ];
    let film = Film::from_pfm(&pfm(dir.path(), &args)).unwrap();
    let corner = film.get(0, 0);
    assert!(
        corner.iter().all(|&c| (c - 0.1).abs() < 1e-6),
        "background {corner:?}"
    );
    let lambert =
        Film::from_pfm(&pfm(dir.path(), &["--model", "lambert", "--size", "32"])).unwrap();
    let blinn = Film::from_pfm(&pfm(dir.path(), &["--size", "32"])).unwrap();
    assert!(
        lambert.max_abs_diff(&blinn) > 0.01,
        "the model flag changes the picture"
    );
}

#[test]
fn several_lights_with_their_colours() {
    let dir = tempdir();
    let base = [
        "--ka", "0", "--ks", "0", "--size", "64", "--pixel", "centre",
    ];
    let mut args = base.to_vec();
    args.extend([
        "--light-dir",
        "-1,0,1",
        "--light-color",
        "1,0,0",
        "--light-dir=1,0,1",
        "--light-color",
        "0,0,1",
    ]);
    let film = Film::from_pfm(&pfm(dir.path(), &args)).unwrap();
    let (left, right) = (film.get(12, 32), film.get(52, 32));
    assert!(
        left[0] > 2.0 * left[2] && left[1] == 0.0,
        "left is lit red: {left:?}"
    );
    assert!(
        right[2] > 2.0 * right[0] && right[1] == 0.0,
        "right is lit blue: {right:?}"
    );

    // One colour applies to every light.
    let mut args = base.to_vec();
    args.extend([
        "--light-dir",
        "-1,0,1",
        "--light-dir",
        "1,0,1",
        "--light-color",
        "0,1,0",
    ]);
    let film = Film::from_pfm(&pfm(dir.path(), &args)).unwrap();
    assert!(film.pixels().iter().all(|p| p[0] == 0.0 && p[2] == 0.0));
    assert!(film.get(12, 32)[1] > 0.0 && film.get(52, 32)[1] > 0.0);
}

#[test]
fn light_directions_are_normalised() {
    let dir = tempdir();
    let a = pfm(dir.path(), &["--light-dir", "0,0,1", "--size", "32"]);
    let b = pfm(dir.path(), &["--light-dir", "0,0,7.5", "--size", "32"]);
    assert_eq!(a, b);
}

#[test]
fn az_el_equals_the_equivalent_direction() {
    let dir = tempdir();
    for (az, el) in [(30.0f32, 60.0f32), (135.0, 45.0), (-100.0, 10.0)] {
        let d = shadelab::shade::az_el_to_dir(az, el);
        let (az, el) = (az.to_string(), el.to_string());
        let dir_text = format!("{},{},{}", d.x, d.y, d.z);
        let by_angles = pfm(
            dir.path(),
            &["--light-az", &az, "--light-el", &el, "--size", "48"],
        );
        let by_dir = pfm(dir.path(), &["--light-dir", &dir_text, "--size", "48"]);
        assert!(by_angles == by_dir, "az {az} el {el} vs {dir_text}");
    }
    // Exactly representable: azimuth 0, elevation 0 is +x.
    let by_angles = pfm(
        dir.path(),
        &["--light-az", "0", "--light-el", "0", "--size", "48"],
    );
    let by_dir = pfm(dir.path(), &["--light-dir", "2,0,0", "--size", "48"]);
    assert!(by_angles == by_dir);
}

#[test]
fn no_light_flag_means_the_default_scenes_light() {
    let dir = tempdir();
    let default = pfm(dir.path(), &["--size", "48"]);
    let explicit = pfm(
        dir.path(),
        &["--light-az", "135", "--light-el", "45", "--size", "48"],
    );
    assert!(default == explicit);
}

fn parse_ms(s: &str) -> f64 {
    let v: f64 = s.parse().unwrap_or_else(|_| panic!("'{s}' is a number"));
    assert!(v.is_finite() && v >= 0.0, "{v}");
    v
}

#[test]
fn repeat_prints_one_timing_line() {
    let dir = tempdir();
    let r = render_ok(dir.path(), &["--size", "32", "--repeat", "3"]);
    assert_eq!(r.stdout.lines().count(), 1, "{}", r.stdout);
    let line = r.stdout.trim_end();
    let rest = line.strip_prefix("median ").expect(line);
    let (median, rest) = rest.split_once(" ms, min ").expect(line);
    let (min, rest) = rest.split_once(" ms, max ").expect(line);
    let max = rest.strip_suffix(" ms over 3 frames").expect(line);
    let (median, min, max) = (parse_ms(median), parse_ms(min), parse_ms(max));
    assert!(min <= median && median <= max, "{line}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file without --out"
    );
}

#[test]
fn repeat_with_out_writes_the_last_frame() {
    let dir = tempdir();
    let r = render_ok(
        dir.path(),
        &["--size", "32x16", "--repeat", "2", "--out", "r.pfm"],
    );
    assert!(
        r.stdout.trim_end().ends_with(" ms over 2 frames"),
        "{}",
        r.stdout
    );
    assert_eq!(r.stdout.lines().count(), 1);
    let bytes = std::fs::read(dir.path().join("r.pfm")).unwrap();
    assert_eq!(
        Film::from_pfm(&bytes).map(|f| (f.width(), f.height())),
        Some((32, 16))
    );
}

#[test]
fn help_documents_every_flag() {
    let dir = tempdir();
    let r = run_in(dir.path(), &["render", "--help"]);
    assert_eq!(r.code, Some(0));
    for flag in [
        "--model",
        "--light-dir",
        "--light-color",
        "--light-az",
        "--light-el",
        "--ka",
        "--kd",
        "--ks",
        "--shininess",
        "--ambient ",
        "--ambient-color",
        "--diffuse-color",
        "--specular-color",
        "--size",
        "--pixel",
        "--tolerance",
        "--background",
        "--out",
        "--repeat",
    ] {
        assert!(
            r.stdout.contains(flag),
            "{flag} is missing from\n{}",
            r.stdout
        );
    }
    assert!(r.stdout.contains("[default: blinn-phong]"));
    assert!(r.stdout.contains("[default: 512]"));
    assert!(r.stdout.contains("degrees"));
    let top = run_in(dir.path(), &["--help"]);
    assert_eq!(top.code, Some(0));
    assert!(top.stdout.contains("render"));
}

#[test]
fn version() {
    let r = run_in(&std::env::temp_dir(), &["--version"]);
    assert_eq!(r.code, Some(0));
    assert_eq!(
        r.stdout.trim_end(),
        format!("shadelab {}", env!("CARGO_PKG_VERSION"))
    );
}

/// Runs `shadelab render <args>` in a fresh directory and checks the failure:
/// the exit code, one line on stderr naming `flag`, nothing on stdout, no
/// panic, no file left behind. Returns the line.
fn assert_bad(args: &[&str], flag: &str, code: i32) -> String {
    let dir = tempdir();
    let mut argv = vec!["render"];
    argv.extend_from_slice(args);
    let r = run_in(dir.path(), &argv);
    assert!(
        !r.stderr.contains("panicked"),
        "{args:?} panicked: {}",
        r.stderr
    );
    assert_eq!(
        r.code,
        Some(code),
        "{args:?}: exit code; stderr: {}",
        r.stderr
    );
    let line = r.stderr.strip_suffix('\n').unwrap_or(&r.stderr);
    assert!(
        !line.contains('\n'),
        "{args:?}: more than one line:\n{}",
        r.stderr
    );
    assert!(line.starts_with("error: "), "{args:?}: {line}");
    assert!(
        line.contains(flag),
        "{args:?}: '{line}' does not name {flag}"
    );
    assert_eq!(r.stdout, "", "{args:?}");
    let left: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
    line.to_string()
}

macro_rules! bad {
    ($($name:ident: [$($arg:expr),* $(,)?] => $flag:expr, $code:expr;)*) => {$(
        #[test]
        fn $name() {
            assert_bad(&[$($arg),*], $flag, $code);
        }
    )*};
}

bad! {
    ka_nan: ["--ka", "nan", "--size", "16", "--out", "x.png"] => "--ka", 2;
    kd_inf: ["--kd", "inf", "--size", "16", "--out", "x.png"] => "--kd", 2;
    ks_negative: ["--ks", "-0.5", "--size", "16", "--out", "x.png"] => "--ks", 2;
    ka_not_a_number: ["--ka", "lots", "--size", "16", "--out", "x.png"] => "--ka", 2;
    ka_overflowing_f32: ["--ka", "1e39", "--size", "16", "--out", "x.png"] => "--ka", 2;
    shininess_negative: ["--shininess", "-1", "--size", "16", "--out", "x.png"] => "--shininess", 2;
    shininess_too_large: ["--shininess", "1e8", "--size", "16", "--out", "x.png"] => "--shininess", 2;
    shininess_nan: ["--shininess", "NaN", "--size", "16", "--out", "x.png"] => "--shininess", 2;
    light_dir_zero: ["--light-dir", "0,0,0", "--size", "16", "--out", "x.png"] => "--light-dir", 2;
    light_dir_two_numbers: ["--light-dir", "1,2", "--size", "16", "--out", "x.png"] => "--light-dir", 2;
    light_dir_letters: ["--light-dir", "a,b,c", "--size", "16", "--out", "x.png"] => "--light-dir", 2;
    light_dir_nan: ["--light-dir", "nan,0,1", "--size", "16", "--out", "x.png"] => "--light-dir", 2;
    light_dir_inf: ["--light-dir", "0,inf,1", "--size", "16", "--out", "x.png"] => "--light-dir", 2;
    light_color_malformed: ["--light-color", "1,2", "--size", "16", "--out", "x.png"] => "--light-color", 2;
    light_color_negative: ["--light-color", "1,-1,1", "--size", "16", "--out", "x.png"] => "--light-color", 2;
    light_color_inf: ["--light-color", "inf,1,1", "--size", "16", "--out", "x.png"] => "--light-color", 2;
    light_colors_mismatched: [
        "--light-dir", "1,0,1", "--light-dir", "-1,0,1",
        "--light-color", "1,0,0", "--light-color", "0,1,0", "--light-color", "0,0,1",
        "--size", "16", "--out", "x.png",
    ] => "--light-color", 2;
    light_colors_for_the_default_light: [
        "--light-color", "1,0,0", "--light-color", "0,1,0", "--size", "16", "--out", "x.png",
    ] => "--light-color", 2;
    light_az_without_el: ["--light-az", "30", "--size", "16", "--out", "x.png"] => "--light-el", 2;
    light_el_without_az: ["--light-el", "30", "--size", "16", "--out", "x.png"] => "--light-az", 2;
    light_az_el_unpaired: [
        "--light-az", "30", "--light-az", "60", "--light-el", "10", "--size", "16", "--out", "x.png",
    ] => "--light-el", 2;
    light_az_with_light_dir: [
        "--light-dir", "0,0,1", "--light-az", "30", "--light-el", "10", "--size", "16", "--out", "x.png",
    ] => "--light-dir", 2;
    light_az_nan: ["--light-az", "nan", "--light-el", "10", "--size", "16", "--out", "x.png"] => "--light-az", 2;
    light_el_inf: ["--light-az", "0", "--light-el", "-inf", "--size", "16", "--out", "x.png"] => "--light-el", 2;
    size_zero: ["--size", "0", "--out", "x.png"] => "--size", 2;
    size_over_the_limit: ["--size", "16385", "--out", "x.png"] => "--size", 2;
    size_height_over_the_limit: ["--size", "16x16385", "--out", "x.png"] => "--size", 2;
    size_zero_height: ["--size", "64x0", "--out", "x.png"] => "--size", 2;
    size_malformed: ["--size", "64x48x2", "--out", "x.png"] => "--size", 2;
    size_negative: ["--size", "-64", "--out", "x.png"] => "--size", 2;
    ambient_two_numbers: ["--ambient", "1,1", "--size", "16", "--out", "x.png"] => "--ambient", 2;
    ambient_nan: ["--ambient", "nan,nan,nan", "--size", "16", "--out", "x.png"] => "--ambient", 2;
    background_inf: ["--background", "inf,0,0", "--size", "16", "--out", "x.png"] => "--background", 2;
    ambient_color_negative: ["--ambient-color", "-1,0,0", "--size", "16", "--out", "x.png"] => "--ambient-color", 2;
    diffuse_color_letters: ["--diffuse-color", "a,b,c", "--size", "16", "--out", "x.png"] => "--diffuse-color", 2;
    specular_color_four_numbers: ["--specular-color", "1,1,1,1", "--size", "16", "--out", "x.png"] => "--specular-color", 2;
    model_unknown: ["--model", "gouraud", "--size", "16", "--out", "x.png"] => "--model", 2;
    pixel_unknown: ["--pixel", "ssaa", "--size", "16", "--out", "x.png"] => "--pixel", 2;
    tolerance_zero: ["--tolerance", "0", "--size", "16", "--out", "x.png"] => "--tolerance", 2;
    tolerance_nan: ["--tolerance", "nan", "--size", "16", "--out", "x.png"] => "--tolerance", 2;
    repeat_zero: ["--repeat", "0", "--size", "16"] => "--repeat", 2;
    repeat_not_a_count: ["--repeat", "2.5", "--size", "16"] => "--repeat", 2;
    out_missing: ["--size", "16"] => "--out", 2;
    out_unknown_extension: ["--size", "16", "--out", "x.jpg"] => "--out", 2;
    out_without_extension: ["--size", "16", "--out", "sphere"] => "--out", 2;
    out_unwritable: ["--size", "16", "--out", "/nonexistent/dir/x.png"] => "--out", 1;
    unknown_flag: ["--kz", "1", "--out", "x.png"] => "--kz", 2;
    missing_value: ["--out", "x.png", "--ka"] => "--ka", 2;
}

#[test]
fn a_zero_direction_says_what_was_expected() {
    let line = assert_bad(
        &["--light-dir", "0,0,0", "--out", "x.png"],
        "--light-dir",
        2,
    );
    assert_eq!(
        line,
        "error: --light-dir: expected a non-zero direction X,Y,Z, got '0,0,0'"
    );
}

#[test]
fn an_unknown_extension_is_refused_before_rendering() {
    let start = Instant::now();
    let line = assert_bad(&["--size", "16384", "--out", "huge.jpg"], "--out", 2);
    assert!(line.contains(".png"), "{line}");
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "it rendered first"
    );
}

#[test]
fn an_unwritable_path_is_refused_before_rendering() {
    let start = Instant::now();
    assert_bad(
        &["--size", "16384", "--out", "/nonexistent/dir/huge.png"],
        "--out",
        1,
    );
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "it rendered first"
    );
}

#[test]
fn a_directory_is_not_a_file() {
    let dir = tempdir();
    std::fs::create_dir(dir.path().join("d.png")).unwrap();
    let r = run_in(dir.path(), &["render", "--size", "16", "--out", "d.png"]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    assert!(r.stderr.starts_with("error: --out: ") && !r.stderr.contains("panicked"));
}

#[test]
fn an_existing_file_is_overwritten() {
    let dir = tempdir();
    std::fs::write(dir.path().join("x.pfm"), b"old").unwrap();
    let bytes = pfm(dir.path(), &["--size", "8"]);
    assert!(bytes.starts_with(b"PF\n8 8\n-1\n"));
}

#[test]
fn negative_values_need_no_equals_sign() {
    let dir = tempdir();
    render_ok(
        dir.path(),
        &["--light-dir", "-1,-1,1", "--size", "8", "--out", "n.png"],
    );
    render_ok(
        dir.path(),
        &[
            "--light-az",
            "-30",
            "--light-el",
            "-10",
            "--size",
            "8",
            "--out",
            "m.png",
        ],
    );
}

// ---------------------------------------------------------------------------
// The toolbox's flags
// ---------------------------------------------------------------------------

fn film(dir: &Path, args: &[&str]) -> Film {
    Film::from_pfm(&pfm(dir, args)).expect("a PFM")
}

#[test]
fn light_specs_match_their_shorthands() {
    let dir = tempdir();
    let short = pfm(dir.path(), &["--light-dir", "1,1,1", "--size", "32"]);
    let spec = pfm(dir.path(), &["--light", "dir:1,1,1", "--size", "32"]);
    assert!(short == spec);
    // Mixed: --light-dir lights first, then --light specs; `@` colours a spec.
    let mixed = film(
        dir.path(),
        &[
            "--light-dir",
            "-1,0,1",
            "--light",
            "dir:1,0,1@0,0,1",
            "--size",
            "32",
        ],
    );
    let [r_left, _, b_left] = mixed.get(4, 16);
    let [r_right, _, b_right] = mixed.get(27, 16);
    assert!(r_left == b_left && r_left > 0.5, "white on the left");
    assert!(b_right > 0.5 && r_right < 0.2, "blue on the right");
}

#[test]
fn point_and_spot_specs_render() {
    let dir = tempdir();
    let point = film(dir.path(), &["--light", "point:0,0,3", "--size", "32"]);
    let far = film(
        dir.path(),
        &["--light", "point:0,0,3", "--attenuation", "--size", "32"],
    );
    let (near_c, far_c) = (point.get(16, 16)[0], far.get(16, 16)[0]);
    assert!(far_c < near_c / 2.0, "1/d² with d ≈ 2: {far_c} vs {near_c}");
    // A narrow spot lights the middle of the sphere and not its rim.
    let spot = film(
        dir.path(),
        &[
            "--light",
            "spot:0,0,3:0,0,-1:10",
            "--ka",
            "0",
            "--size",
            "32",
        ],
    );
    assert!(spot.get(16, 16)[0] > 0.5);
    assert_eq!(spot.get(4, 16)[0], 0.0);
    let soft = film(
        dir.path(),
        &[
            "--light",
            "spot:0,0,3:0,0,-1:10:2:5@1,0.5,0.25",
            "--size",
            "32",
        ],
    );
    let [r, g, b] = soft.get(16, 16);
    assert!(r > g && g > b, "the spec's colour applies");
}

#[test]
fn camera_scale_and_plane_flags_render() {
    let dir = tempdir();
    let base = pfm(dir.path(), &["--size", "32"]);
    for args in [
        &["--view", "30,60"][..],
        &["--perspective", "40"],
        &["--scale", "1,0.5,1"],
        &["--scale", "1,0.5,1", "--normals", "model-matrix"],
        &["--plane", "--view", "90,70"],
        &["--earth", "172"],
    ] {
        let mut argv = args.to_vec();
        argv.extend_from_slice(&["--size", "32"]);
        let other = pfm(dir.path(), &argv);
        assert!(other != base, "{args:?} changes the picture");
    }
    // The default view, spelled out, is the default.
    let spelled = pfm(dir.path(), &["--view", "0,90", "--size", "32"]);
    assert!(spelled == base);
}

#[test]
fn help_documents_the_toolbox_flags() {
    let dir = tempdir();
    let r = run_in(dir.path(), &["render", "--help"]);
    for flag in [
        "--light ",
        "--attenuation",
        "--view",
        "--perspective",
        "--scale",
        "--normals",
        "--plane",
        "--earth",
    ] {
        assert!(r.stdout.contains(flag), "{flag} is missing");
    }
}

bad! {
    light_spec_unknown_kind: ["--light", "area:0,0,1", "--size", "16", "--out", "x.png"] => "--light", 2;
    light_spec_no_kind: ["--light", "0,0,1", "--size", "16", "--out", "x.png"] => "--light", 2;
    light_spec_zero_dir: ["--light", "dir:0,0,0", "--size", "16", "--out", "x.png"] => "--light", 2;
    light_spec_bad_point: ["--light", "point:1,nan,0", "--size", "16", "--out", "x.png"] => "--light", 2;
    light_spec_bad_colour: ["--light", "dir:0,0,1@1,1", "--size", "16", "--out", "x.png"] => "--light", 2;
    spot_missing_angle: ["--light", "spot:0,0,3:0,0,-1", "--size", "16", "--out", "x.png"] => "--light", 2;
    spot_angle_too_wide: ["--light", "spot:0,0,3:0,0,-1:181", "--size", "16", "--out", "x.png"] => "--light", 2;
    spot_zero_axis: ["--light", "spot:0,0,3:0,0,0:20", "--size", "16", "--out", "x.png"] => "--light", 2;
    spot_negative_exponent: ["--light", "spot:0,0,3:0,0,-1:20:-1", "--size", "16", "--out", "x.png"] => "--light", 2;
    spot_inner_beyond_edge: ["--light", "spot:0,0,3:0,0,-1:20:0:25", "--size", "16", "--out", "x.png"] => "--light", 2;
    view_one_number: ["--view", "30", "--size", "16", "--out", "x.png"] => "--view", 2;
    view_nan: ["--view", "nan,30", "--size", "16", "--out", "x.png"] => "--view", 2;
    perspective_zero: ["--perspective", "0", "--size", "16", "--out", "x.png"] => "--perspective", 2;
    perspective_180: ["--perspective", "180", "--size", "16", "--out", "x.png"] => "--perspective", 2;
    scale_zero: ["--scale", "1,0,1", "--size", "16", "--out", "x.png"] => "--scale", 2;
    scale_huge: ["--scale", "1,1e7,1", "--size", "16", "--out", "x.png"] => "--scale", 2;
    normals_unknown: ["--normals", "transpose", "--size", "16", "--out", "x.png"] => "--normals", 2;
    earth_day_zero: ["--earth", "0", "--size", "16", "--out", "x.png"] => "--earth", 2;
    earth_day_367: ["--earth", "367", "--size", "16", "--out", "x.png"] => "--earth", 2;
}

#[test]
fn insolation_prints_the_daily_mean() {
    let dir = tempdir();
    let r = run_in(dir.path(), &["insolation", "--lat", "0", "--day", "81"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let q: f64 = r
        .stdout
        .split_whitespace()
        .next()
        .and_then(|t| t.parse().ok())
        .expect("the value comes first");
    // Near the March equinox δ ≈ 0: Q = S0/π at the equator, within the
    // small declination left on day 81.
    let s0_over_pi = 1361.0 / std::f64::consts::PI;
    assert!((q - s0_over_pi).abs() < 1.0, "{q}");
    assert!(r.stdout.contains("W/m²"));
    let night = run_in(dir.path(), &["insolation", "--lat=-90", "--day", "172"]);
    assert!(night.stdout.starts_with("0.00 W/m²"), "{}", night.stdout);
    for (args, flag) in [
        (&["insolation", "--lat", "91", "--day", "1"][..], "--lat"),
        (&["insolation", "--lat", "nan", "--day", "1"], "--lat"),
        (&["insolation", "--lat", "10", "--day", "0"], "--day"),
        (&["insolation", "--lat", "10"], "--day"),
    ] {
        let r = run_in(dir.path(), args);
        assert_eq!(r.code, Some(2), "{args:?}");
        assert!(
            r.stderr.starts_with("error: ") && r.stderr.contains(flag),
            "{}",
            r.stderr
        );
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    }
}

#[test]
fn every_brdf_model_renders() {
    let dir = tempdir();
    let base = pfm(dir.path(), &["--size", "24"]);
    for model in [
        "lambert-brdf",
        "phong-normalized",
        "blinn-phong-normalized",
        "blinn-phong-conserving",
        "oren-nayar",
        "cook-torrance",
        "ward",
        "retroreflective",
    ] {
        let f = film(dir.path(), &["--model", model, "--size", "24"]);
        assert!(
            f.pixels()
                .iter()
                .flatten()
                .all(|c| c.is_finite() && *c >= 0.0)
        );
        assert!(
            pfm(dir.path(), &["--model", model, "--size", "24"]) != base,
            "{model}"
        );
    }
    // The parameters reach the model.
    let rough = pfm(
        dir.path(),
        &["--model", "cook-torrance", "--alpha", "0.6", "--size", "24"],
    );
    let smooth = pfm(
        dir.path(),
        &[
            "--model",
            "cook-torrance",
            "--alpha",
            "0.05",
            "--size",
            "24",
        ],
    );
    assert!(rough != smooth);
}

#[test]
fn meshes_and_maps_render() {
    let dir = tempdir();
    let exact = film(dir.path(), &["--size", "48"]);
    for args in [
        &["--mesh", "uv:8", "--shading", "gouraud"][..],
        &["--mesh", "uv:8", "--shading", "flat"],
        &["--mesh", "ico:2", "--no-renormalize"],
        &[
            "--mesh",
            "uv:12",
            "--shading",
            "flat",
            "--normal-map",
            "high-poly",
        ],
        &["--bump", "ridges", "--bump-strength", "0.1"],
        &["--normal-map", "textures/bumps_normal.png"],
        &[
            "--normal-map",
            "textures/bumps_normal.png",
            "--normal-map-y-down",
        ],
        &["--texture", "textures/checker.png"],
    ] {
        let mut argv = args.to_vec();
        argv.extend_from_slice(&["--size", "48"]);
        let f = film(dir.path(), &argv);
        assert!(
            f.max_abs_diff(&exact) > 0.01,
            "{args:?} changes the picture"
        );
    }
    // A height map given as a path that exists is read from there.
    let assets = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/textures/noise_height.png"
    );
    let by_path = pfm(dir.path(), &["--bump", assets, "--size", "32"]);
    let by_name = pfm(
        dir.path(),
        &["--bump", "textures/noise_height.png", "--size", "32"],
    );
    assert!(by_path == by_name);
}

#[test]
fn diagrams_are_written_as_png() {
    let dir = tempdir();
    for kind in [
        "gonio",
        "lobes",
        "vectors",
        "cube",
        "insolation",
        "ptm-error",
    ] {
        let name = format!("{kind}.png");
        let r = render_ok(
            dir.path(),
            &["--diagram", kind, "--size", "320x240", "--out", &name],
        );
        assert!(
            r.stdout.contains(&format!("{kind} diagram")),
            "{}",
            r.stdout
        );
        let img = image::open(dir.path().join(&name))
            .expect("a PNG")
            .to_rgba8();
        assert_eq!(img.dimensions(), (320, 240));
        let ink = img.pixels().filter(|p| p[0] < 128).count();
        assert!(ink > 100, "{kind}: {ink} dark pixels");
    }
    let oren = render_ok(
        dir.path(),
        &[
            "--diagram",
            "gonio",
            "--model",
            "oren-nayar",
            "--theta-i",
            "60",
            "--out",
            "on.png",
        ],
    );
    assert!(oren.stdout.starts_with("wrote on.png"));
}

bad! {
    model_unknown_brdf: ["--model", "disney", "--size", "16", "--out", "x.png"] => "--model", 2;
    albedo_above_one: ["--model", "oren-nayar", "--albedo", "1.5", "--size", "16", "--out", "x.png"] => "--albedo", 2;
    alpha_zero: ["--model", "cook-torrance", "--alpha", "0", "--size", "16", "--out", "x.png"] => "--alpha", 2;
    f0_negative: ["--model", "cook-torrance", "--f0", "-0.1", "--size", "16", "--out", "x.png"] => "--f0", 2;
    normalized_kd_above_one: ["--model", "phong-normalized", "--kd", "1.5", "--size", "16", "--out", "x.png"] => "--model", 2;
    mesh_odd_uv: ["--mesh", "uv:7", "--size", "16", "--out", "x.png"] => "--mesh", 2;
    mesh_unknown: ["--mesh", "cube:2", "--size", "16", "--out", "x.png"] => "--mesh", 2;
    mesh_too_fine: ["--mesh", "ico:9", "--size", "16", "--out", "x.png"] => "--mesh", 2;
    shading_unknown: ["--mesh", "uv:8", "--shading", "toon", "--size", "16", "--out", "x.png"] => "--shading", 2;
    bump_unknown: ["--bump", "waves", "--size", "16", "--out", "x.png"] => "--bump", 2;
    bump_missing_file: ["--bump", "nowhere.png", "--size", "16", "--out", "x.png"] => "--bump", 2;
    bump_outside_assets: ["--bump", "../Cargo.png", "--size", "16", "--out", "x.png"] => "--bump", 2;
    bump_strength_negative: ["--bump", "bumps", "--bump-strength", "-1", "--size", "16", "--out", "x.png"] => "--bump-strength", 2;
    normal_map_missing: ["--normal-map", "none.png", "--size", "16", "--out", "x.png"] => "--normal-map", 2;
    texture_missing: ["--texture", "none.png", "--size", "16", "--out", "x.png"] => "--texture", 2;
    diagram_unknown: ["--diagram", "pie", "--size", "16", "--out", "x.png"] => "--diagram", 2;
    diagram_as_pfm: ["--diagram", "lobes", "--size", "16", "--out", "x.pfm"] => "--out", 2;
    diagram_theta_90: ["--diagram", "gonio", "--theta-i", "90", "--size", "16", "--out", "x.png"] => "--theta-i", 2;
    diagram_day_zero: ["--diagram", "insolation", "--day", "0", "--size", "16", "--out", "x.png"] => "--day", 2;
}

// ---------------------------------------------------------------------------
// The course commands
// ---------------------------------------------------------------------------

#[test]
fn check_passes_the_built_in_course_from_any_directory() {
    let dir = tempdir();
    let r = run_in(dir.path(), &["check"]);
    assert_eq!(r.code, Some(0), "{}\n{}", r.stdout, r.stderr);
    let lines: Vec<&str> = r.stdout.lines().collect();
    let ok = lines.iter().filter(|l| l.starts_with("ok ")).count();
    assert!(ok >= 10, "{}", r.stdout);
    assert!(
        lines.last().is_some_and(|l| l.ends_with("lessons passed")),
        "{}",
        r.stdout
    );
}

#[test]
fn check_fails_a_broken_lesson_with_its_location() {
    let dir = tempdir();
    std::fs::write(
        dir.path().join("bad.ron"),
        "(\n  format_version: 1,\n  id: \"bad\",\n  titel: \"T\",\n  summary: \"S\",\n  steps: [],\n)\n",
    )
    .unwrap();
    let r = run_in(dir.path(), &["check", "bad.ron"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stdout.contains("bad.ron:4:3:"), "{}", r.stdout);
    assert!(r.stdout.contains("did you mean `title`?"), "{}", r.stdout);
}

#[test]
fn lessons_json_lists_steps_with_indices_kinds_and_question_ids() {
    let dir = tempdir();
    let r = run_in(dir.path(), &["lessons", "--json"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let lessons = v.as_array().expect("an array");
    assert!(lessons.len() >= 10);
    let kinds = ["text", "scene", "diagram", "compare", "code", "question"];
    for l in lessons {
        assert!(l["id"].is_string() && l["title"].is_string());
        for (i, s) in l["steps"].as_array().expect("steps").iter().enumerate() {
            assert_eq!(s["index"].as_u64(), Some(i as u64));
            let kind = s["kind"].as_str().expect("kind");
            assert!(kinds.contains(&kind), "{kind}");
            assert_eq!(
                kind == "question",
                s.get("question").is_some_and(|q| q.is_string()),
                "{s}"
            );
        }
    }
    let plain = run_in(dir.path(), &["lessons"]);
    assert_eq!(plain.code, Some(0));
    assert!(plain.stdout.contains("light-and-surfaces"));
}

#[test]
fn render_writes_a_lesson_step() {
    let dir = tempdir();
    let r = run_in(dir.path(), &["lessons", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let mut done = std::collections::HashSet::new();
    for l in v.as_array().expect("array") {
        let id = l["id"].as_str().expect("id");
        for s in l["steps"].as_array().expect("steps") {
            let kind = s["kind"].as_str().expect("kind").to_string();
            if !["scene", "diagram", "compare"].contains(&kind.as_str())
                || !done.insert(kind.clone())
            {
                continue;
            }
            let step = s["index"].to_string();
            let name = format!("{kind}.png");
            let out = render_ok(
                dir.path(),
                &[
                    "--lesson", id, "--step", &step, "--size", "64", "--out", &name,
                ],
            );
            assert!(
                out.stdout.contains(&format!("lesson {id}, step {step}")),
                "{}",
                out.stdout
            );
            let img = image::open(dir.path().join(&name)).expect("PNG");
            assert_eq!(img.height(), 64);
        }
    }
    assert_eq!(
        done.len(),
        3,
        "the course has scene, diagram and compare steps"
    );
}

bad! {
    lesson_unknown: ["--lesson", "nope", "--step", "0", "--out", "x.png"] => "--lesson", 2;
    lesson_without_step: ["--lesson", "diffuse", "--out", "x.png"] => "--step", 2;
    lesson_step_out_of_range: ["--lesson", "diffuse", "--step", "999", "--out", "x.png"] => "--step", 2;
    lesson_text_step: ["--lesson", "light-and-surfaces", "--step", "0", "--out", "x.png"] => "--step", 2;
    lesson_bad_choice: ["--lesson", "diffuse", "--step", "1", "--choice", "Z", "--out", "x.png"] => "--choice", 2;
    // A step brings its own scene: flags that would be ignored are refused.
    lesson_with_a_model: ["--lesson", "diffuse", "--step", "3", "--model", "phong", "--out", "x.png"] => "--model", 2;
    lesson_with_a_light: ["--lesson", "diffuse", "--step", "3", "--light-dir", "1,0,1", "--out", "x.png"] => "--light-dir", 2;
    lesson_with_a_diagram: ["--lesson", "diffuse", "--step", "3", "--diagram", "lobes", "--out", "x.png"] => "--diagram", 2;
    lesson_without_out_or_repeat: ["--lesson", "diffuse", "--step", "3"] => "--out", 2;
    step_without_lesson: ["--step", "3", "--size", "16", "--out", "x.png"] => "--step", 2;
    choice_without_lesson: ["--choice", "B", "--size", "16", "--out", "x.png"] => "--choice", 2;
    student_without_lesson: ["--student", "ada", "--size", "16", "--out", "x.png"] => "--student", 2;
    // Diagram flags without the diagram that reads them.
    theta_i_without_diagram: ["--theta-i", "40", "--size", "16", "--out", "x.png"] => "--theta-i", 2;
    day_with_the_lobes_diagram: ["--diagram", "lobes", "--day", "172", "--size", "64", "--out", "x.png"] => "--day", 2;
    lobe_n_with_a_lesson: ["--lesson", "diffuse", "--step", "3", "--lobe-n", "5", "--out", "x.png"] => "--lobe-n", 2;
    // Flags that modify another that is not given.
    bump_strength_without_bump: ["--bump-strength", "0.05", "--size", "16", "--out", "x.png"] => "--bump-strength", 2;
    shading_without_mesh: ["--shading", "gouraud", "--size", "16", "--out", "x.png"] => "--shading", 2;
    no_renormalize_with_gouraud: ["--mesh", "uv:8", "--shading", "gouraud", "--no-renormalize", "--size", "16", "--out", "x.png"] => "--no-renormalize", 2;
    sigma_with_phong: ["--model", "phong", "--sigma", "0.2", "--size", "16", "--out", "x.png"] => "--sigma", 2;
    alpha_with_ward: ["--model", "ward", "--alpha", "0.2", "--size", "16", "--out", "x.png"] => "--alpha", 2;
    albedo_with_cook_torrance: ["--model", "cook-torrance", "--albedo", "0.5", "--size", "16", "--out", "x.png"] => "--albedo", 2;
    normal_map_y_down_alone: ["--normal-map-y-down", "--size", "16", "--out", "x.png"] => "--normal-map-y-down", 2;
}

#[test]
fn modifier_flags_go_with_what_they_modify() {
    let dir = tempdir();
    for args in [
        &["--bump", "bumps", "--bump-strength", "0.05"][..],
        &["--mesh", "uv:8", "--shading", "phong", "--no-renormalize"],
        &["--model", "oren-nayar", "--albedo", "0.5", "--sigma", "0.2"],
        &["--model", "cook-torrance", "--alpha", "0.1", "--f0", "0.5"],
        &["--model", "ward", "--alpha-x", "0.1", "--alpha-y", "0.2"],
        &[
            "--model",
            "retroreflective",
            "--albedo",
            "0.5",
            "--retro-weight",
            "0.5",
            "--retro-exponent",
            "10",
        ],
        &["--model", "lambert-brdf", "--albedo", "0.5"],
        &["--normal-map", "high-poly", "--normal-map-y-down"],
    ] {
        assert_renders(dir.path(), "16", args);
    }
}

/// `shadelab render --size SIZE --out x.png ARGS…` succeeds.
fn assert_renders(dir: &Path, size: &str, args: &[&str]) {
    let mut argv = vec!["render", "--size", size, "--out", "x.png"];
    argv.extend_from_slice(args);
    let r = run_in(dir, &argv);
    assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
}

#[test]
fn diagram_flags_go_with_their_diagrams() {
    let dir = tempdir();
    for args in [
        &["--diagram", "gonio", "--theta-i", "40"][..],
        &[
            "--diagram",
            "vectors",
            "--theta-i",
            "40",
            "--theta-o",
            "-10",
        ],
        &["--diagram", "cube", "--cube-angle", "30"],
        &["--diagram", "insolation", "--day", "172"],
        &["--diagram", "lobes", "--lobe-n", "5"],
    ] {
        assert_renders(dir.path(), "64", args);
    }
}

#[test]
fn render_times_a_lesson_step() {
    let dir = tempdir();
    let timed = run_in(
        dir.path(),
        &[
            "render",
            "--lesson",
            "spot-lights",
            "--step",
            "1",
            "--size",
            "32",
            "--repeat",
            "2",
        ],
    );
    assert_eq!(timed.code, Some(0), "{}", timed.stderr);
    let line = timed.stdout.trim();
    assert!(
        line.starts_with("median ") && line.ends_with(" over 2 frames"),
        "{line}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no --out, no file"
    );
    // With --out the last frame is written, the same image as without
    // --repeat.
    for (name, extra) in [("t.pfm", &["--repeat", "1"][..]), ("o.pfm", &[][..])] {
        let mut argv = vec![
            "render",
            "--lesson",
            "spot-lights",
            "--step",
            "1",
            "--size",
            "32",
            "--student",
            "ada",
            "--out",
            name,
        ];
        argv.extend_from_slice(extra);
        let r = run_in(dir.path(), &argv);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
    }
    assert_eq!(
        std::fs::read(dir.path().join("t.pfm")).unwrap(),
        std::fs::read(dir.path().join("o.pfm")).unwrap()
    );
}

#[test]
fn export_copies_a_log_and_refuses_to_overwrite_without_force() {
    let dir = tempdir();
    let line = r#"{"v":1,"t":"2026-12-01T10:00:00.123Z","event":"session_start","student":"ada","session":"s","app":"0.1.0"}"#;
    std::fs::write(dir.path().join("l.jsonl"), format!("{line}\n")).unwrap();
    let ok = run_in(
        dir.path(),
        &["export", "--log", "l.jsonl", "--out", "copy.jsonl"],
    );
    assert_eq!(ok.code, Some(0), "{}", ok.stderr);
    assert!(
        ok.stdout.starts_with("wrote copy.jsonl (1 events"),
        "{}",
        ok.stdout
    );
    assert_eq!(
        std::fs::read(dir.path().join("copy.jsonl")).unwrap(),
        std::fs::read(dir.path().join("l.jsonl")).unwrap()
    );
    let again = run_in(
        dir.path(),
        &["export", "--log", "l.jsonl", "--out", "copy.jsonl"],
    );
    assert_eq!(again.code, Some(2));
    assert!(again.stderr.contains("--force"), "{}", again.stderr);
    let forced = run_in(
        dir.path(),
        &[
            "export",
            "--log",
            "l.jsonl",
            "--out",
            "copy.jsonl",
            "--force",
        ],
    );
    assert_eq!(forced.code, Some(0), "{}", forced.stderr);
    let missing = run_in(
        dir.path(),
        &["export", "--log", "none.jsonl", "--out", "x.jsonl"],
    );
    assert_eq!(missing.code, Some(1));
    assert!(
        missing.stderr.starts_with("error: --log: "),
        "{}",
        missing.stderr
    );
}

#[test]
fn the_window_refuses_an_unknown_lesson_or_student_before_opening() {
    let dir = tempdir();
    let r = run_in(dir.path(), &["--lesson", "nope"]);
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.starts_with("error: --lesson: "), "{}", r.stderr);
    let s = run_in(dir.path(), &["--student", "has spaces"]);
    assert_eq!(s.code, Some(2));
    assert!(s.stderr.starts_with("error: --student: "), "{}", s.stderr);
}

#[test]
fn an_exam_copy_passes_check_and_holds_no_answers() {
    let dir = tempdir();
    let course = dir.path().join("course");
    std::fs::create_dir_all(&course).unwrap();
    let lesson = concat!(env!("CARGO_MANIFEST_DIR"), "/lessons/03_specular.ron");
    std::fs::copy(lesson, course.join("03_specular.ron")).unwrap();
    let r = run_in(
        dir.path(),
        &["exam", "course", "--out", "copy", "--key", "key.ron"],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let check = run_in(dir.path(), &["check", "copy"]);
    assert_eq!(check.code, Some(0), "{}", check.stdout);
    let key = std::fs::read_to_string(dir.path().join("key.ron")).unwrap();
    assert!(key.contains("brightest"), "{key}");
    let copy = std::fs::read_to_string(dir.path().join("copy/03_specular.ron")).unwrap();
    assert!(
        copy.contains("key:[]") || copy.contains("key: []"),
        "keys emptied"
    );
}

/// `shadelab bench`: a quick run of one family writes JSON for scripts and
/// the plot, reports its progress on stderr, and refuses bad flags before
/// any work.
#[test]
fn bench_quick_json_and_plot() {
    let dir = tempdir();
    let r = run_in(
        dir.path(),
        &[
            "bench",
            "--quick",
            "--family",
            "cook-torrance",
            "--json",
            "--plot",
            "pareto.png",
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stderr.contains("[ 1/1] cook-torrance"), "{}", r.stderr);
    assert!(r.stderr.contains("adaptive"), "{}", r.stderr);
    let json: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON on stdout");
    let cases = json["cases"].as_array().expect("cases");
    assert_eq!(cases.len(), 1);
    assert_eq!(cases[0]["family"], "cook-torrance");
    let names: Vec<_> = cases[0]["outcomes"]
        .as_array()
        .expect("outcomes")
        .iter()
        .map(|o| o["competitor"].as_str().expect("a name").to_string())
        .collect();
    assert_eq!(
        names,
        [
            "centre",
            "grid-4x4",
            "grid-16x16",
            "naive-centre",
            "naive-4x4",
            "adaptive"
        ]
    );
    let plot = image::open(dir.path().join("pareto.png")).expect("a PNG");
    assert!(plot.width() >= 800 && plot.height() >= 600);

    let r = run_in(dir.path(), &["bench", "--family", "sphere"]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr.contains("--family") && r.stderr.contains("lab-sphere"),
        "{}",
        r.stderr
    );
    let r = run_in(dir.path(), &["bench", "--quick", "--plot", "p.jpg"]);
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("--plot: expected a .png"), "{}", r.stderr);
    let r = run_in(dir.path(), &["bench", "--quick", "--plot", "no/such/p.png"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("--plot: cannot write"), "{}", r.stderr);
}

/// `shadelab bench --sweep`: the toolbox aa's thresholds, every setting
/// from "refine all that varies" to "never" in the JSON with the default
/// among them, and the flags it cannot take refused.
#[test]
fn bench_sweep_quick_json() {
    let dir = tempdir();
    let r = run_in(
        dir.path(),
        &[
            "bench",
            "--sweep",
            "--quick",
            "--family",
            "cook-torrance",
            "--json",
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stderr.contains("[ 1/1] cook-torrance"), "{}", r.stderr);
    assert!(r.stderr.contains("×1 (the default)"), "{}", r.stderr);
    let json: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON on stdout");
    let points = json["cases"][0]["points"].as_array().expect("points");
    assert_eq!(points.len(), 12);
    assert_eq!(points[0]["factor"], 0.0);
    assert_eq!(points[6]["factor"], 1.0);
    assert!(points[11]["factor"].is_null(), "never: {}", points[11]);
    assert!(
        json["pick"].is_number(),
        "the rule's pick: {}",
        json["pick"]
    );
    assert_eq!(points[11]["refined"], 0.0);
    assert_eq!(json["families"][0]["family"], "cook-torrance");

    let r = run_in(dir.path(), &["bench", "--sweep", "--plot", "p.png"]);
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("--plot"), "{}", r.stderr);
    let r = run_in(
        dir.path(),
        &["bench", "--sweep", "--quick", "--family", "lab-sphere"],
    );
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("--sweep covers") && r.stderr.contains("bump-sphere"),
        "{}",
        r.stderr
    );
}
