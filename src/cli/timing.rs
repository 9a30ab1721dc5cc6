//! The `--repeat` summary: median, min and max of the timed frames.

use std::time::Duration;

/// Median, min and max frame time in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    pub frames: usize,
}

/// Summarises the frame times; `None` for no frames. The median of an even
/// count is the mean of the two middle times.
#[must_use]
pub fn summarize(times: &[Duration]) -> Option<Summary> {
    let mut ms: Vec<f64> = times.iter().map(|t| t.as_secs_f64() * 1e3).collect();
    ms.sort_by(f64::total_cmp);
    let n = ms.len();
    let (&min_ms, &max_ms) = (ms.first()?, ms.last()?);
    let median_ms = if n % 2 == 1 {
        ms[n / 2]
    } else {
        (ms[n / 2 - 1] + ms[n / 2]) / 2.0
    };
    Some(Summary {
        median_ms,
        min_ms,
        max_ms,
        frames: n,
    })
}

/// Milliseconds to at least three significant digits (two decimals from
/// 1 ms, three below), more below 0.1 ms so that fast frames do not all
/// print as `0.00`.
#[must_use]
pub fn fmt_ms(ms: f64) -> String {
    if ms >= 1.0 {
        format!("{ms:.2}")
    } else if ms >= 0.1 {
        format!("{ms:.3}")
    } else if ms >= 0.001 {
        format!("{ms:.4}")
    } else {
        format!("{ms:.6}")
    }
}

impl std::fmt::Display for Summary {
    /// `median 0.412 ms, min 0.391 ms, max 0.530 ms over 500 frames`: the one
    /// line scripts parse, so "frames" stays plural even for one frame.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "median {} ms, min {} ms, max {} ms over {} frames",
            fmt_ms(self.median_ms),
            fmt_ms(self.min_ms),
            fmt_ms(self.max_ms),
            self.frames
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: &[u64]) -> Vec<Duration> {
        v.iter().map(|&m| Duration::from_micros(m * 10)).collect()
    }

    #[test]
    fn median_min_max() {
        let s = summarize(&ms(&[53, 39, 41])).unwrap();
        assert_eq!(
            s.to_string(),
            "median 0.410 ms, min 0.390 ms, max 0.530 ms over 3 frames"
        );
        let s = summarize(&ms(&[4, 1, 3, 2])).unwrap();
        assert!((s.median_ms - 0.025).abs() < 1e-12, "{s:?}");
        assert_eq!((s.min_ms, s.max_ms, s.frames), (0.01, 0.04, 4));
        assert_eq!(summarize(&[]), None);
    }

    #[test]
    fn small_times_keep_digits() {
        assert_eq!(fmt_ms(123.456), "123.46");
        assert_eq!(fmt_ms(1.7149), "1.71");
        assert_eq!(fmt_ms(0.5123), "0.512");
        assert_eq!(fmt_ms(0.0123), "0.0123");
        assert_eq!(fmt_ms(0.0000123), "0.000012");
    }
}
