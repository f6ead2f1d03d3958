//! What the actor outputs: groups of action components ("heads"), each with its own
//! parameters, activation and scale, so that a group's parameters can be selected by name
//! (federation of the paper's v_d and K_v heads, SPEC §5–6).

use serde::{Deserialize, Serialize};

/// How a head squashes its outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Squash {
    /// `tanh`, into (-1, 1).
    Tanh,
    /// The logistic sigmoid, into (0, 1).
    Sigmoid,
}

/// One group of action components.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Head {
    /// Name, used in parameter names (`actor.head.NAME.weight`).
    pub name: String,
    /// Number of components.
    pub size: usize,
    /// Activation.
    pub squash: Squash,
    /// Multiplier after the activation (e.g. Pendulum's 2 N·m).
    pub scale: f32,
}

/// The actor's heads, in action order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionSpec {
    /// Heads in order; their sizes add up to the action dimension.
    pub heads: Vec<Head>,
}

impl ActionSpec {
    /// Total number of action components.
    pub fn dim(&self) -> usize {
        self.heads.iter().map(|h| h.size).sum()
    }

    /// Lowest and highest value of every component.
    pub fn bounds(&self) -> Vec<(f32, f32)> {
        self.heads
            .iter()
            .flat_map(|h| {
                let b = match h.squash {
                    Squash::Tanh => (-h.scale, h.scale),
                    Squash::Sigmoid => (0.0, h.scale),
                };
                std::iter::repeat_n(b, h.size)
            })
            .collect()
    }

    /// The fireswarm action (SPEC §4): heading correction `(a0, a1)` and `v_d` in [-1, 1],
    /// `K_phi` and `K_v` in [0, 1], one head each.
    pub fn fireswarm() -> Self {
        let head = |name: &str, size, squash| Head { name: name.into(), size, squash, scale: 1.0 };
        Self {
            heads: vec![
                head("heading", 2, Squash::Tanh),
                head("v_d", 1, Squash::Tanh),
                head("k_phi", 1, Squash::Sigmoid),
                head("k_v", 1, Squash::Sigmoid),
            ],
        }
    }
}
