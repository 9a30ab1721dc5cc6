//! "Which normal?": a tessellated sphere drawn by a triangle rasteriser, lit
//! three ways.
//!
//! - **Flat**: one normal per triangle (the face normal), one colour per facet.
//! - **Gouraud**: the lighting is evaluated at the vertices (the lecture's
//!   vertex shader) and the colour interpolated across each triangle, so a
//!   highlight that falls between vertices is smeared or lost.
//! - **Phong**: the vertex normal is interpolated, renormalised
//!   (`N = normalize(normalInterp)` in the lecture's fragment shader) and
//!   lit at every pixel. [`RasterOptions::renormalize`] = `false` skips the
//!   renormalisation: |Σ μᵢNᵢ| < 1 inside a triangle, so the facets darken
//!   toward their centres.
//!
//! [`Mesh::sphere`] builds the tessellation ([`MeshKind`]: `uv:N` or
//! `ico:N`), [`rasterize`] fills a [`GBuffer`] of [`Fragment`]s at sample
//! resolution (depth, perspective-correct world position, normal, Gouraud
//! colour), and the caller lights the fragments, e.g. with
//! [`crate::shade::radiance`], through [`GBuffer::resolve`].

mod geometry;
mod raster;

pub use geometry::{CUBE_HALF, MAX_ICO_LEVEL, MAX_UV_SEGMENTS, Mesh, MeshError, MeshKind};
pub use raster::{
    Fragment, GBuffer, MAX_SAMPLES, MAX_SAMPLES_PER_SIDE, PixelMask, RasterError, RasterOptions,
    Shading, rasterize, rasterize_masked,
};

#[cfg(test)]
mod tests;
