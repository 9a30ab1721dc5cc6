//! The course embedded in the binary (see `build.rs`): the lesson files of
//! `lessons/` and the textures of `assets/textures/`.

use std::path::Path;

include!(concat!(env!("OUT_DIR"), "/course.rs"));

/// The embedded bytes of an asset named relative to `assets/` (such as
/// `textures/checker.png`), also when named by its path under the source
/// tree's `assets/` folder.
#[must_use]
pub fn embedded_asset(path: &Path) -> Option<&'static [u8]> {
    let assets = crate::render::assets_dir();
    ASSET_FILES.iter().find_map(|&(name, bytes)| {
        (path == Path::new(name) || path == assets.join(name)).then_some(bytes)
    })
}
