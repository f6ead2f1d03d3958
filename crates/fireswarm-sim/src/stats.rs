//! Means over seeds with 95 % confidence intervals (Student t).

use serde::Serialize;

/// A mean and the half-width of its 95 % confidence interval (`NaN` from a single value).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanCi {
    /// Mean.
    pub mean: f64,
    /// Half-width of the interval: the mean is in `mean ± half_width`.
    pub half_width: f64,
    /// Sample standard deviation.
    pub std: f64,
}

impl MeanCi {
    /// `mean ± half_width` with `digits` decimals (`mean` alone if there is no interval).
    pub fn show(&self, digits: usize) -> String {
        if self.half_width.is_finite() {
            format!("{:.*} ± {:.*}", digits, self.mean, digits, self.half_width)
        } else {
            format!("{:.*}", digits, self.mean)
        }
    }
}

/// The 97.5 % quantile of Student's t with `df` degrees of freedom (standard tables; the
/// normal 1.960 beyond 30).
fn t_975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042,
    ];
    TABLE.get(df.wrapping_sub(1)).copied().unwrap_or(1.960)
}

/// Mean and 95 % interval of `values` (NaN half-width for fewer than two values).
pub fn mean_ci95(values: &[f64]) -> MeanCi {
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return MeanCi { mean, half_width: f64::NAN, std: f64::NAN };
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let std = var.sqrt();
    MeanCi { mean, half_width: t_975(n - 1) * std / (n as f64).sqrt(), std }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_interval() {
        // 1..5: mean 3, s = sqrt(2.5), half-width 2.776 * sqrt(2.5) / sqrt(5) = 1.9629.
        let m = mean_ci95(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(m.mean, 3.0);
        assert!((m.half_width - 2.776 * (0.5f64).sqrt()).abs() < 1e-12);
        assert_eq!(m.show(2), "3.00 ± 1.96");
        let one = mean_ci95(&[7.0]);
        assert!(one.half_width.is_nan());
        assert_eq!(one.show(1), "7.0");
        assert_eq!(t_975(100), 1.960);
    }
}
