//! What the clock itself adds to the intervals the coupling times.
//!
//! An interval timed between two `Instant::now()` readings also holds the
//! second half of the first reading and the first half of the second: on
//! this project's VM about 29 ns, where an FMU's getter takes 60-100 ns.
//! Left in, the readings around every sampled set and get (two intervals
//! per element and step) were booked as FMU get/set time and the master's
//! own work looked like none (0.000 us a step). Each timed interval here
//! has one reading's cost taken off; the readings themselves stay in the
//! wall time, the master's bookkeeping.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The cost one clock reading adds to an interval: the median of back to
/// back readings, measured once per process.
pub fn reading() -> Duration {
    static READING: OnceLock<Duration> = OnceLock::new();
    *READING.get_or_init(|| median_pair(1001))
}

/// `d`, an interval measured between two readings, less what the
/// `readings` readings it holds added to it.
pub fn less_readings(d: Duration, readings: u32) -> Duration {
    d.saturating_sub(reading() * readings)
}

fn median_pair(n: usize) -> Duration {
    // a first reading may fault in the vDSO page
    let _ = Instant::now();
    let mut pairs: Vec<Duration> = (0..n)
        .map(|_| {
            let a = Instant::now();
            Instant::now() - a
        })
        .collect();
    pairs.sort_unstable();
    pairs[n / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reading_is_taken_off_each_interval_and_never_below_zero() {
        let r = reading();
        // a clock reading is well under a millisecond on any machine this
        // runs on; zero only where the clock does not advance between two
        // readings (a coarse clock), which takes nothing off
        assert!(r < Duration::from_millis(1), "{r:?}");
        let d = Duration::from_micros(5);
        assert_eq!(less_readings(d, 2), d.saturating_sub(2 * r));
        assert_eq!(less_readings(Duration::ZERO, 1), Duration::ZERO);
        assert_eq!(less_readings(d, 0), d);
    }
}
