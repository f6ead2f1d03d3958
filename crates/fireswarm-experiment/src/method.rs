//! The methods a run can fly (SPEC §8).

use serde::{Deserialize, Serialize};

/// How the fleet is controlled (each variant's summary: [`Method::about`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// `geometric`.
    Geometric,
    /// `ddpg`.
    Ddpg,
    /// `fedavg`.
    Fedavg,
    /// `weighted`.
    Weighted,
    /// `vdn`.
    Vdn,
    /// `shared`.
    Shared,
    /// `median`.
    Median,
    /// `trimmed_mean`.
    #[serde(rename = "trimmed_mean")]
    TrimmedMean,
    /// `krum`.
    Krum,
}

/// Every method with its name (files, the command line, Python) and its one-line summary
/// (`--help`), in the order tables list them: the one place the list is written.
const METHODS: [(Method, &str, &str); 9] = [
    (
        Method::Geometric,
        "geometric",
        "The non-learning geometric controller (tangent tracking + spacing regulation)",
    ),
    (Method::Ddpg, "ddpg", "Independent DDPG learners, one per UAV (no federation)"),
    (Method::Fedavg, "fedavg", "FL-DDPG with FedAvg: rounds weighted by replay size"),
    (
        Method::Weighted,
        "weighted",
        "FL-DDPG with the paper's performance weights (eq. 12): the paper's method",
    ),
    (
        Method::Vdn,
        "vdn",
        "Value decomposition: per-UAV critics summed into a team critic, decentralised actors",
    ),
    (
        Method::Shared,
        "shared",
        "Parameter sharing: one actor and one critic trained on every UAV's transitions",
    ),
    (Method::Median, "median", "FL-DDPG with a robust server: the coordinate-wise median of the uploads"),
    (
        Method::TrimmedMean,
        "trimmed_mean",
        "FL-DDPG with a robust server: the coordinate-wise mean after dropping `federation.trim` at each end",
    ),
    (
        Method::Krum,
        "krum",
        "FL-DDPG with a robust server: Krum, the upload nearest its neighbours (`federation.krum_f` faulty assumed)",
    ),
];

impl Method {
    /// Every method, in the order tables list them.
    pub const ALL: [Method; METHODS.len()] = {
        let mut all = [Method::Geometric; METHODS.len()];
        let mut k = 0;
        while k < METHODS.len() {
            all[k] = METHODS[k].0;
            k += 1;
        }
        all
    };

    /// The methods `fireswarm compare` runs when none are named: the paper's comparison and
    /// the shared policy. The robust rules are for fleets with faulty clients (name them).
    pub const COMPARED: [Method; 6] = {
        let mut first = [Method::Geometric; 6];
        let mut k = 0;
        while k < first.len() {
            first[k] = METHODS[k].0;
            k += 1;
        }
        first
    };

    fn entry(self) -> &'static (Method, &'static str, &'static str) {
        METHODS.iter().find(|m| m.0 == self).expect("every method is in METHODS")
    }

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        self.entry().1
    }

    /// One line on what it is, for `--help`.
    pub fn about(self) -> &'static str {
        self.entry().2
    }

    /// Whether it trains (every method but the geometric controller).
    pub fn learns(self) -> bool {
        self != Method::Geometric
    }

    /// Whether each UAV can learn on its own, in its own process (a federated client): not
    /// the geometric controller, and not the methods whose UAVs learn through one thing
    /// (VDN's summed critic, the shared networks).
    pub fn learns_apart(self) -> bool {
        !matches!(self, Method::Geometric | Method::Vdn | Method::Shared)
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
