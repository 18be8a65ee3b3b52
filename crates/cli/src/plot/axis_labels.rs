//! Tick labels of the training-curve axes that stay short and distinct whatever the run's
//! length or a metric's range (plotters' defaults print `0k 0k 0k` for a short run and
//! `1.09861` six times for an entropy that barely moves).

/// A step-axis label on an axis running to `max`: whole numbers below 10 000, thousands
/// (`250k`) below 10 million, then millions (`12.5M`).
pub(super) fn step_label(x: f64, max: f64) -> String {
    if max < 1e4 {
        format!("{x:.0}")
    } else if max < 1e7 {
        format!("{:.0}k", x / 1e3)
    } else {
        format!("{:.1}M", x / 1e6)
    }
}

/// A value-axis label on an axis spanning `lo..hi` with about `ticks` labels: as many decimals
/// as the tick spacing needs (at most 9), and never `-0`.
pub(super) fn value_label(y: f64, lo: f64, hi: f64, ticks: usize) -> String {
    let step = (hi - lo).abs() / ticks.max(1) as f64;
    let decimals = if step > 0.0 && step.is_finite() {
        (-step.log10()).ceil().clamp(0.0, 9.0) as usize
    } else {
        2
    };
    let text = format!("{y:.decimals$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_short_and_distinct() {
        assert_eq!(step_label(384.0, 512.0), "384");
        assert_eq!(step_label(250_000.0, 1e6), "250k");
        assert_eq!(step_label(12_500_000.0, 2e7), "12.5M");
        // An entropy that moves in the seventh decimal.
        let (lo, hi) = (1.098_610_0, 1.098_611_2);
        let a = value_label(1.098_610_2, lo, hi, 6);
        let b = value_label(1.098_610_4, lo, hi, 6);
        assert!(a != b, "{a} {b}");
        assert_eq!(value_label(-1e-12, -0.5, 0.5, 6), "0.0");
        assert_eq!(value_label(0.4, -0.5, 0.5, 6), "0.4");
        assert_eq!(value_label(-60.0, -110.0, -10.0, 6), "-60");
    }
}
