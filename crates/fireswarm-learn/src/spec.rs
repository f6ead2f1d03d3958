//! What the actor outputs: groups of action components ("heads"), each with its own
//! parameters, activation and scale, so that a group's parameters can be selected by name
//! (federation of the paper's v_d and K_v heads, SPEC §5–6). The environment defines the
//! heads, and marks those the `paper` federation scope averages; this crate knows nothing of
//! UAVs.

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
    /// Whether the `paper` federation scope averages this head's parameters (the
    /// environment's choice: for the UAVs, the velocity-related heads).
    #[serde(default)]
    pub federated: bool,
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

    /// Heads from `(name, components, low, high)`: `tanh` for a range symmetric about 0,
    /// the sigmoid for one from 0; any other range is refused.
    pub fn from_ranges(ranges: &[(&str, usize, f64, f64)]) -> Result<Self, String> {
        let heads = ranges
            .iter()
            .map(|&(name, size, low, high)| {
                if !(high > 0.0 && high.is_finite()) {
                    Err(format!("head `{name}`: the upper bound must be finite and > 0, got {high}"))
                } else if low == -high {
                    Ok(Head::tanh(name, size, high as f32))
                } else if low == 0.0 {
                    Ok(Head::sigmoid(name, size, high as f32))
                } else {
                    Err(format!("head `{name}`: range [{low}, {high}] is neither [-h, h] nor [0, h]"))
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { heads })
    }

    /// The same heads with those named in `names` marked [`Head::federated`]; a name the
    /// spec lacks is refused.
    pub fn federating(mut self, names: &[&str]) -> Result<Self, String> {
        if let Some(missing) = names.iter().find(|n| !self.has_head(n)) {
            return Err(format!("no head `{missing}` to federate (heads: {})", self.head_names().join(", ")));
        }
        for h in &mut self.heads {
            h.federated = names.contains(&h.name.as_str());
        }
        Ok(self)
    }

    /// An example layout for tests and benchmarks: five components in four heads, a steering
    /// pair and a speed in [-1, 1] and two gains in [0, 1], the speed and its gain federated
    /// (the shape of a UAV planner's action; the real one comes from the environment).
    pub fn example() -> Self {
        Self::from_ranges(&[
            ("heading", 2, -1.0, 1.0),
            ("v_d", 1, -1.0, 1.0),
            ("k_phi", 1, 0.0, 1.0),
            ("k_v", 1, 0.0, 1.0),
        ])
        .and_then(|s| s.federating(&["v_d", "k_v"]))
        .expect("valid ranges")
    }

    /// Whether the spec has a head called `name`.
    pub fn has_head(&self, name: &str) -> bool {
        self.heads.iter().any(|h| h.name == name)
    }

    /// The heads' names, in order.
    pub fn head_names(&self) -> Vec<&str> {
        self.heads.iter().map(|h| h.name.as_str()).collect()
    }
}

impl Head {
    /// `size` components in (-scale, scale).
    pub fn tanh(name: &str, size: usize, scale: f32) -> Self {
        Self { name: name.into(), size, squash: Squash::Tanh, scale, federated: false }
    }

    /// `size` components in (0, scale).
    pub fn sigmoid(name: &str, size: usize, scale: f32) -> Self {
        Self { name: name.into(), size, squash: Squash::Sigmoid, scale, federated: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_pick_the_squash_and_keep_the_bounds() {
        let spec = ActionSpec::from_ranges(&[("steer", 2, -1.0, 1.0), ("gain", 1, 0.0, 2.0)]).unwrap();
        assert_eq!(spec.dim(), 3);
        assert_eq!(spec.bounds(), vec![(-1.0, 1.0), (-1.0, 1.0), (0.0, 2.0)]);
        assert!(spec.has_head("gain") && !spec.has_head("k_v"));
        let e = ActionSpec::from_ranges(&[("odd", 1, 0.5, 1.0)]).unwrap_err();
        assert!(e.contains("`odd`"), "{e}");
    }
}
