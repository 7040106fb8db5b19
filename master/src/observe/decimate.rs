//! Passing on every n-th row to an observer (and the last one), for a run
//! that samples more often than that observer records: `master run
//! --animate` samples poses at the page's frame rate, while the CSV keeps
//! the layout's interval.

use super::Observer;

/// The last row an observer saw but did not pass on, to pass at the end (a
/// run always records its final time). Holding a row reuses the buffer.
#[derive(Debug, Default)]
pub struct LastRow(Option<(f64, Vec<f64>)>);

impl LastRow {
    /// Hold `row` at `t`, in place of what was held.
    pub fn hold(&mut self, t: f64, row: &[f64]) {
        match &mut self.0 {
            Some((held_t, buf)) => {
                *held_t = t;
                buf.clear();
                buf.extend_from_slice(row);
            }
            None => self.0 = Some((t, row.to_vec())),
        }
    }

    /// Forget the held row (the row after it was passed on).
    pub fn clear(&mut self) {
        self.0 = None;
    }

    /// The held row, if any; nothing is held afterwards.
    pub fn take(&mut self) -> Option<(f64, Vec<f64>)> {
        self.0.take()
    }
}

/// Passes rows 0, n, 2n, ... to `inner`, and at the end the last row seen
/// if it was not passed (the run's final time, as every run records it).
pub struct Decimate<O> {
    inner: O,
    every: u64,
    seen: u64,
    held: LastRow,
}

impl<O: Observer> Decimate<O> {
    pub fn new(inner: O, every: u64) -> Self {
        Decimate {
            inner,
            every: every.max(1),
            seen: 0,
            held: LastRow::default(),
        }
    }

    pub fn inner(&self) -> &O {
        &self.inner
    }
}

impl<O: Observer> Observer for Decimate<O> {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        self.inner.start(names)
    }

    fn expect_rows(&mut self, rows: u64) {
        self.inner.expect_rows(rows / self.every + 2);
    }

    fn sample(&mut self, t: f64, row: &[f64]) -> std::io::Result<()> {
        let pass = self.seen.is_multiple_of(self.every);
        self.seen += 1;
        if pass {
            self.held.clear();
            return self.inner.sample(t, row);
        }
        self.held.hold(t, row);
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        let last = match self.held.take() {
            Some((t, row)) => self.inner.sample(t, &row),
            None => Ok(()),
        };
        let done = self.inner.finish();
        last.and(done)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Times(Vec<f64>, bool);

    impl Observer for Times {
        fn start(&mut self, _: &[String]) -> std::io::Result<()> {
            Ok(())
        }
        fn sample(&mut self, t: f64, _: &[f64]) -> std::io::Result<()> {
            self.0.push(t);
            Ok(())
        }
        fn finish(&mut self) -> std::io::Result<()> {
            self.1 = true;
            Ok(())
        }
    }

    #[test]
    fn keeps_every_nth_row_and_the_last() {
        // sampled every 0.01 s up to 0.105 (a final partial step): every
        // 4th row is 0, 0.04, 0.08, then the final row
        let mut d = Decimate::new(Times::default(), 4);
        d.start(&[]).unwrap();
        let mut times: Vec<f64> = (0..=10).map(|k| k as f64 * 0.01).collect();
        times.push(0.105);
        for &t in &times {
            d.sample(t, &[t]).unwrap();
        }
        d.finish().unwrap();
        assert_eq!(d.inner().0, vec![0.0, 0.04, 0.08, 0.105]);
        assert!(d.inner().1);
        // a last row that falls on the pattern is not repeated
        let mut d = Decimate::new(Times::default(), 2);
        for t in [0.0, 1.0, 2.0] {
            d.sample(t, &[]).unwrap();
        }
        d.finish().unwrap();
        assert_eq!(d.inner().0, vec![0.0, 2.0]);
    }
}
