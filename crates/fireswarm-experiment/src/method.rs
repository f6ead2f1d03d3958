//! The methods a run can fly (SPEC §8).

use serde::{Deserialize, Serialize};

/// How the fleet is controlled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The non-learning geometric controller (tangent tracking + spacing regulation).
    Geometric,
    /// Independent DDPG learners, one per UAV (no federation).
    Ddpg,
    /// FL-DDPG with FedAvg: rounds weighted by replay size.
    Fedavg,
    /// FL-DDPG with the paper's performance weights (eq. 12): the paper's method.
    Weighted,
    /// Value decomposition: per-UAV critics summed into a team critic, decentralised actors.
    Vdn,
}

impl Method {
    /// Every method, in the order tables list them.
    pub const ALL: [Method; 5] =
        [Method::Geometric, Method::Ddpg, Method::Fedavg, Method::Weighted, Method::Vdn];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Geometric => "geometric",
            Method::Ddpg => "ddpg",
            Method::Fedavg => "fedavg",
            Method::Weighted => "weighted",
            Method::Vdn => "vdn",
        }
    }

    /// One line on what it is, for `--help`.
    pub fn about(self) -> &'static str {
        match self {
            Method::Geometric => {
                "The non-learning geometric controller (tangent tracking + spacing regulation)"
            }
            Method::Ddpg => "Independent DDPG learners, one per UAV (no federation)",
            Method::Fedavg => "FL-DDPG with FedAvg: rounds weighted by replay size",
            Method::Weighted => "FL-DDPG with the paper's performance weights (eq. 12): the paper's method",
            Method::Vdn => {
                "Value decomposition: per-UAV critics summed into a team critic, decentralised actors"
            }
        }
    }

    /// Whether it trains (every method but the geometric controller).
    pub fn learns(self) -> bool {
        self != Method::Geometric
    }
}

impl std::str::FromStr for Method {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Method::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
            format!("unknown method `{s}` (one of {})", names.join(", "))
        })
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_serde_uses_them() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>(), Ok(m));
            assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{}\"", m.name()));
        }
        assert!("fl-ddpg".parse::<Method>().unwrap_err().contains("one of geometric"));
    }
}
