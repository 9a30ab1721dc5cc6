//! Embeds the course: every `lessons/*.ron` and every `assets/textures/*.png`,
//! so the lab works from any directory with no files beside it.

use std::fmt::Write as _;
use std::path::Path;

fn files(dir: &str, ext: &str) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(ext))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

fn main() {
    println!("cargo:rerun-if-changed=lessons");
    println!("cargo:rerun-if-changed=assets/textures");
    let root = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let mut out =
        String::from("/// The course's lesson files: (file name, contents), in file order.\n");
    out.push_str("pub const LESSON_FILES: &[(&str, &str)] = &[\n");
    for name in files(&format!("{root}/lessons"), ".ron") {
        println!("cargo:rerun-if-changed=lessons/{name}");
        let _ = writeln!(
            out,
            "    ({name:?}, include_str!({:?})),",
            format!("{root}/lessons/{name}")
        );
    }
    out.push_str("];\n/// The assets the course may name: (path under assets/, bytes).\n");
    out.push_str("pub const ASSET_FILES: &[(&str, &[u8])] = &[\n");
    for name in files(&format!("{root}/assets/textures"), ".png") {
        println!("cargo:rerun-if-changed=assets/textures/{name}");
        let _ = writeln!(
            out,
            "    ({:?}, include_bytes!({:?})),",
            format!("textures/{name}"),
            format!("{root}/assets/textures/{name}")
        );
    }
    out.push_str("];\n");
    let dest = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("course.rs");
    std::fs::write(dest, out).expect("OUT_DIR is writable");
}
