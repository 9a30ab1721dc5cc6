//! Shading Lab: an exact, fast lab for learning how light meets surfaces.
//!
//! Data flows one way: a [`Scene`] and [`RenderSettings`] go into a
//! [`Renderer`], which fills a linear-radiance [`Film`]; the film is written
//! as PFM, EXR or 8-bit sRGB PNG, or shown by a front end.
#![forbid(unsafe_code)]

pub mod app;
pub mod bench;
pub mod gui;
pub mod lesson;
pub mod log;
pub mod quiz;
pub mod reference;
pub mod render;
pub mod shade;
pub mod tui;

pub use render::{Film, PixelMode, RenderSettings, Renderer, Scene, render};
pub use shade::{Light, Material, Model};
