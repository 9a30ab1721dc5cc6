//! The pure shading core: materials, lights and the lecture's reflection
//! models, written to be read next to the slides.
//!
//! Nothing here knows about pixels, windows or terminals. Every function works
//! on unit vectors in one frame: `N` the surface normal, `L` the unit vector
//! from the surface toward the light, `V` the unit vector toward the viewer.

mod blinn_phong;
pub mod brdf;
mod fastmath;
mod half_vector;
mod lambert;
mod light;
pub mod limits;
mod material;
mod model;
mod phong;
mod radiance;
pub mod seasons;

pub use blinn_phong::{blinn_phong, blinn_phong_by};
pub use fastmath::{
    ATAN2_NONNEG_ERROR, INT_MAX_STEPS, NEAR_D, atan2_nonneg, exp_neg, int_exponent, ln_1m,
    near_suffices, pow_1m, pow_1m_int, pow_1m_near,
};
pub use half_vector::HalfVector;
pub use lambert::lambert;
pub use light::{Light, LightSample, az_el_to_dir, dir_to_az_el};
pub use limits::{MAX_COEFFICIENT, MAX_COLOR, MAX_POSITION, MIN_LIGHT_DISTANCE};
pub use material::{MAX_SHININESS, Material};
pub use model::Model;
pub use phong::{phong, phong_by};
pub use radiance::{ShadingPoint, light_factors, radiance};
