//! The memory a run may plan to use, so that a scenario whose fire history (or a learner
//! whose replay) would not fit is refused before anything is allocated (issue 9).

/// Environment variable that overrides the budget, in GiB (a positive number).
pub const BUDGET_ENV: &str = "FIRESWARM_MEMORY_GB";

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// The budget in bytes: `FIRESWARM_MEMORY_GB` if set, else half of this machine's memory
/// (`MemTotal` of `/proc/meminfo`), else 8 GiB where that cannot be read.
pub fn memory_budget_bytes() -> Result<f64, String> {
    if let Ok(v) = std::env::var(BUDGET_ENV) {
        return match v.trim().parse::<f64>() {
            Ok(g) if g.is_finite() && g > 0.0 => Ok(g * GIB),
            _ => Err(format!("{BUDGET_ENV} must be a positive number of GiB, got `{v}`")),
        };
    }
    Ok(machine_memory_bytes().map_or(8.0 * GIB, |m| m / 2.0))
}

fn machine_memory_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// `Err` naming `what` and both sizes if `bytes` exceeds the budget.
pub fn check(what: &str, bytes: f64) -> Result<(), String> {
    let budget = memory_budget_bytes()?;
    if bytes > budget {
        let source = if std::env::var_os(BUDGET_ENV).is_some() {
            BUDGET_ENV.to_string()
        } else {
            format!("half this machine's memory; set {BUDGET_ENV} to change it")
        };
        return Err(format!(
            "{what} would need about {}, over the memory budget of {} ({source})",
            size(bytes),
            size(budget)
        ));
    }
    Ok(())
}

/// `bytes` in GiB, or MiB below one GiB.
fn size(bytes: f64) -> String {
    if bytes >= GIB {
        format!("{:.1} GiB", bytes / GIB)
    } else {
        format!("{:.1} MiB", bytes / (1024.0 * 1024.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_over_the_budget_names_what_and_both_sizes() {
        let e = check("the fire history (2 snapshots)", 1e18).unwrap_err();
        assert!(e.contains("fire history") && e.contains("GiB") && e.contains(BUDGET_ENV), "{e}");
        assert!(check("a small thing", 1e6).is_ok());
    }
}
