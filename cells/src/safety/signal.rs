//! Sensor streams ("topics", thesis Fig 4.8) that CBF nodes subscribe to.

use std::collections::VecDeque;

/// A bounded stream of samples with a running sample counter, written by the world at the
/// sensor rate and read by subscribers that remember how far they have read.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalStream {
    samples: VecDeque<f64>,
    capacity: usize,
    /// Number of samples ever pushed; the newest sample has number `total - 1`.
    total: u64,
}

impl SignalStream {
    /// A stream keeping the last `capacity` samples (at least one).
    pub fn new(capacity: usize) -> Self {
        Self { samples: VecDeque::with_capacity(capacity.max(1)), capacity: capacity.max(1), total: 0 }
    }

    /// Appends a sample, dropping the oldest one if full.
    pub fn push(&mut self, value: f64) {
        if self.samples.len() == self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back(value);
        self.total += 1;
    }

    /// Number of samples ever pushed.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The newest sample.
    pub fn latest(&self) -> Option<f64> {
        self.samples.back().copied()
    }

    /// Samples numbered `from..total` that are still kept, oldest first.
    pub fn since(&self, from: u64) -> impl Iterator<Item = f64> + '_ {
        let kept_from = self.total - self.samples.len() as u64;
        let skip = from.saturating_sub(kept_from).min(self.samples.len() as u64) as usize;
        self.samples.iter().skip(skip).copied()
    }

    /// The newest `count` samples, oldest first.
    pub fn last(&self, count: usize) -> impl Iterator<Item = f64> + '_ {
        self.samples.iter().skip(self.samples.len().saturating_sub(count)).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subscribers_read_what_is_new_and_still_kept() {
        let mut stream = SignalStream::new(4);
        for value in 0..6 {
            stream.push(f64::from(value));
        }
        assert_eq!(stream.total(), 6);
        assert_eq!(stream.since(3).collect::<Vec<_>>(), [3.0, 4.0, 5.0]);
        assert_eq!(stream.since(0).collect::<Vec<_>>(), [2.0, 3.0, 4.0, 5.0]);
        assert_eq!(stream.since(6).count(), 0);
        assert_eq!(stream.last(2).collect::<Vec<_>>(), [4.0, 5.0]);
        assert_eq!(stream.latest(), Some(5.0));
    }
}
