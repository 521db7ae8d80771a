//! Frame-time statistics for the F3 overlay and the `--report-frames` benchmark.

use std::collections::VecDeque;
use std::time::Duration;

/// Frames kept for the statistics.
const WINDOW: usize = 240;

/// The last frames' durations: the whole interval between frames and the CPU work inside one.
#[derive(Debug, Clone, Default)]
pub struct FrameStats {
    intervals: VecDeque<Duration>,
    work: VecDeque<Duration>,
    /// Time of the last pick.
    pub last_pick: Option<Duration>,
}

/// Summary of one series in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Summary {
    /// Mean.
    pub mean: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Samples.
    pub count: usize,
}

impl FrameStats {
    /// Records one frame: `interval` since the previous frame started, `work` spent building
    /// and submitting it.
    pub fn record(&mut self, interval: Duration, work: Duration) {
        for (q, v) in [(&mut self.intervals, interval), (&mut self.work, work)] {
            if q.len() == WINDOW {
                q.pop_front();
            }
            q.push_back(v);
        }
    }

    /// Interval between frames.
    pub fn interval(&self) -> Summary {
        summarise(&self.intervals)
    }

    /// Work per frame.
    pub fn work(&self) -> Summary {
        summarise(&self.work)
    }

    /// Forgets the samples (after a stall such as loading).
    #[cfg(feature = "testing")]
    pub fn clear(&mut self) {
        self.intervals.clear();
        self.work.clear();
    }
}

/// The `q`-th quantile (0…1) of the durations, in milliseconds (0 when there are none): the
/// smallest sample that at least that share of the samples do not exceed.
pub(crate) fn percentile(q: &VecDeque<Duration>, quantile: f64) -> f64 {
    let mut ms: Vec<f64> = q.iter().map(|d| d.as_secs_f64() * 1e3).collect();
    if ms.is_empty() {
        return 0.0;
    }
    ms.sort_by(f64::total_cmp);
    let n = ms.len();
    ms[((n as f64 * quantile).ceil() as usize).clamp(1, n) - 1]
}

pub(crate) fn summarise(q: &VecDeque<Duration>) -> Summary {
    if q.is_empty() {
        return Summary::default();
    }
    let mut ms: Vec<f64> = q.iter().map(|d| d.as_secs_f64() * 1e3).collect();
    ms.sort_by(f64::total_cmp);
    let n = ms.len();
    Summary {
        mean: ms.iter().sum::<f64>() / n as f64,
        p95: ms[((n as f64 * 0.95).ceil() as usize).clamp(1, n) - 1],
        max: ms[n - 1],
        count: n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summaries_cover_the_window() {
        let mut s = FrameStats::default();
        assert_eq!(s.interval().count, 0);
        for i in 1..=300u64 {
            s.record(Duration::from_millis(i), Duration::from_millis(1));
        }
        let i = s.interval();
        assert_eq!(i.count, WINDOW);
        assert_eq!(i.max, 300.0);
        assert!((i.mean - 180.5).abs() < 1e-9);
        assert_eq!(s.work().p95, 1.0);
        assert_eq!(percentile(&s.intervals, 0.99), 298.0);
        assert_eq!(percentile(&VecDeque::new(), 0.99), 0.0);
    }
}
