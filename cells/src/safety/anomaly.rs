//! Online anomaly detection over a torque stream, as a control barrier function (thesis
//! §4.3.2, Fig 4.11): h(x) = threshold − score(x) ≥ 0 iff the stream looks normal.

use super::signal::SignalStream;

/// Parameters of the z-score detector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZScoreParams {
    /// The score above which a sample is anomalous (in standard deviations).
    pub threshold_sigma: f64,
    /// Clean samples needed before the detector judges anything (h = threshold meanwhile).
    pub warmup_samples: u64,
    /// How many of the newest samples the score is the maximum over.
    pub window_samples: usize,
    /// Lower bound of the standard deviation (sensor resolution), in the stream's unit.
    pub min_std: f64,
}

impl Default for ZScoreParams {
    fn default() -> Self {
        Self { threshold_sigma: 6.0, warmup_samples: 40, window_samples: 5, min_std: 0.01 }
    }
}

/// An online z-score detector with Welford's running mean and variance.
///
/// Semantics (documented in the barrier library, so designers know the limits):
/// - The model of "normal" is learned only from samples scored below the threshold, so an
///   anomaly never becomes the new normal.
/// - The node subscribes to the stream when it is ticked. If it was not ticked on the previous
///   tick (its branch was inactive), it skips the backlog and reads only the samples of the
///   current tick, but keeps what it learned: a gripper detector learned on the first carried
///   nut still knows what "holding a nut" looks like for the next one.
/// - Until `warmup_samples` clean samples were seen, h(x) = threshold (cannot judge yet): a
///   fault during warm-up is not detected.
#[derive(Clone, Debug, PartialEq)]
pub struct ZScoreDetector {
    params: ZScoreParams,
    count: u64,
    mean: f64,
    m2: f64,
    read_up_to: u64,
    last_tick: u64,
    last_score: f64,
}

impl ZScoreDetector {
    /// A detector that has seen nothing.
    pub fn new(params: ZScoreParams) -> Self {
        Self { params, count: 0, mean: 0.0, m2: 0.0, read_up_to: 0, last_tick: 0, last_score: 0.0 }
    }

    /// The score of the last evaluation.
    pub fn last_score(&self) -> f64 {
        self.last_score
    }

    fn std(&self) -> f64 {
        if self.count < 2 { self.params.min_std } else { (self.m2 / (self.count - 1) as f64).sqrt().max(self.params.min_std) }
    }

    fn score(&self, value: f64) -> f64 {
        (value - self.mean).abs() / self.std()
    }

    fn learn(&mut self, value: f64) {
        self.count += 1;
        let delta = value - self.mean;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (value - self.mean);
    }

    /// Reads the new samples of `stream` at executor tick `tick` and returns
    /// h = threshold − (max score over the newest `window_samples` samples).
    pub fn evaluate(&mut self, stream: &SignalStream, tick: u64, samples_per_tick: u64) -> f64 {
        let continuous = self.last_tick != 0 && tick == self.last_tick + 1;
        let from = if continuous { self.read_up_to } else { stream.total().saturating_sub(samples_per_tick.max(1)) };
        self.last_tick = tick;
        self.read_up_to = stream.total();
        let new: Vec<f64> = stream.since(from).collect();
        let window_start = new.len().saturating_sub(self.params.window_samples.max(1));
        let mut worst = 0.0_f64;
        for (position, &value) in new.iter().enumerate() {
            let judged = self.count >= self.params.warmup_samples;
            let score = if judged { self.score(value) } else { 0.0 };
            if score < self.params.threshold_sigma {
                self.learn(value);
            }
            if position >= window_start {
                worst = worst.max(score);
            }
        }
        self.last_score = worst;
        self.params.threshold_sigma - worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SimRng;

    fn feed(stream: &mut SignalStream, rng: &mut SimRng, mean: f64, n: usize) {
        for _ in 0..n {
            stream.push(rng.normal(mean, 0.02));
        }
    }

    #[test]
    fn detects_a_level_shift_after_warmup_and_recovers() {
        let mut stream = SignalStream::new(1000);
        let mut rng = SimRng::new(3, "torque");
        let mut detector = ZScoreDetector::new(ZScoreParams::default());
        for tick in 1..=20 {
            feed(&mut stream, &mut rng, 0.9, 10);
            assert!(detector.evaluate(&stream, tick, 10) >= 0.0, "false alarm at tick {tick}");
        }
        feed(&mut stream, &mut rng, 0.1, 10);
        assert!(detector.evaluate(&stream, 21, 10) < 0.0, "the drop is an anomaly");
        assert!(detector.last_score() > 6.0);
        // The anomaly was not learned: back to normal is normal again.
        feed(&mut stream, &mut rng, 0.9, 10);
        assert!(detector.evaluate(&stream, 22, 10) >= 0.0);
    }

    #[test]
    fn a_gap_skips_the_backlog_but_keeps_the_model() {
        let mut stream = SignalStream::new(1000);
        let mut rng = SimRng::new(4, "torque");
        let mut detector = ZScoreDetector::new(ZScoreParams::default());
        for tick in 1..=10 {
            feed(&mut stream, &mut rng, 0.9, 10);
            detector.evaluate(&stream, tick, 10);
        }
        // Not ticked for a while: the gripper was open (torque 0) — that backlog is skipped.
        feed(&mut stream, &mut rng, 0.0, 200);
        feed(&mut stream, &mut rng, 0.9, 10);
        assert!(detector.evaluate(&stream, 40, 10) >= 0.0);
    }

    #[test]
    fn nothing_is_judged_during_warmup() {
        let mut stream = SignalStream::new(100);
        let mut detector = ZScoreDetector::new(ZScoreParams { warmup_samples: 1000, ..ZScoreParams::default() });
        stream.push(0.0);
        stream.push(100.0);
        assert!((detector.evaluate(&stream, 1, 2) - 6.0).abs() < 1e-12);
    }
}
