//! Which reflection model a scene uses.

use serde::{Deserialize, Serialize};

/// The lecture's models. Every model includes the ambient term
/// ka·Ia·ambient_colour and the diffuse term; they differ in the specular.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Model {
    /// Ambient + diffuse only: no specular term at all.
    Lambert,
    /// Specular (R·V)^n with R = 2(N·L)N − L.
    Phong,
    /// Specular (N·H)^n with H = (L + V)/|L + V|.
    #[default]
    BlinnPhong,
}

impl Model {
    /// All models, in the order the lecture introduces them.
    pub const ALL: [Model; 3] = [Model::Lambert, Model::Phong, Model::BlinnPhong];

    /// The spelling used by the command line and the lessons.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Model::Lambert => "lambert",
            Model::Phong => "phong",
            Model::BlinnPhong => "blinn-phong",
        }
    }

    /// Whether the model has a specular term.
    #[must_use]
    pub fn has_specular(self) -> bool {
        self != Model::Lambert
    }
}

impl std::fmt::Display for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Model {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Model::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("expected lambert, phong or blinn-phong, got '{s}'"))
    }
}
