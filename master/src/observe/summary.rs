//! The end-of-run summary.

use std::fmt;
use std::time::Duration;

/// Per hinge: the largest gap between its ports during the run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HingeSummary {
    pub name: String,
    /// m
    pub max_gap: f64,
    /// When the largest gap occurred, s.
    pub max_gap_time: f64,
    /// Gap right after placement, m.
    pub initial_gap: f64,
}

/// The element that ended the simulation before the stop time (its
/// fmi2DoStep returned fmi2Discard with fmi2Terminated true), and the time
/// it reached.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StoppedBy {
    pub element: String,
    /// s
    pub time: f64,
}

/// What a run did and what it cost.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    pub layout: String,
    pub algorithm: String,
    pub parallel: bool,
    /// Threads the parallel Jacobi steps used (1 when every step ran on
    /// one: serial, one CPU, or the governor found one faster).
    pub threads: usize,
    /// Macro steps that ran on `threads` threads.
    pub parallel_steps: u64,
    /// Runs of parallel steps they came in: each hands the elements to the
    /// threads and back (a recorded row does not end one; a serial block of
    /// the governor, a failure, a stop request or the end does).
    pub parallel_runs: u64,
    pub start: f64,
    /// Time reached (the stop time, or where the run ended early).
    pub end: f64,
    /// Macro steps done.
    pub steps: u64,
    /// Macro step, s.
    pub step: f64,
    /// Wall time of the stepping loop.
    pub wall: Duration,
    /// Wall time of instantiation-to-first-step (set-up, placement).
    pub init_wall: Duration,
    /// Wall time spent inside the elements' doStep (in parallel Jacobi: the
    /// wall time of the stepping phases).
    pub step_phase: Duration,
    /// Wall time inside the elements' fmi2Get* / fmi2Set* calls of serial
    /// steps (a parallel step's exchange is in `step_phase`).
    #[serde(default)]
    pub exchange: Duration,
    /// Set when an element ended the simulation (the run is a success).
    #[serde(default)]
    pub stopped_by: Option<StoppedBy>,
    /// Time inside each element's doStep.
    pub per_element: Vec<(String, Duration)>,
    pub hinges: Vec<HingeSummary>,
    /// Rows recorded.
    pub rows: u64,
    /// Warnings raised during set-up (placement, stability).
    pub notes: Vec<String>,
}

impl Summary {
    pub fn simulated(&self) -> f64 {
        self.end - self.start
    }

    /// Simulated time per wall time.
    pub fn real_time_factor(&self) -> f64 {
        self.simulated() / self.wall.as_secs_f64().max(1e-12)
    }

    /// Wall time outside the elements' calls (doStep, get, set).
    pub fn overhead(&self) -> Duration {
        self.wall
            .saturating_sub(self.step_phase)
            .saturating_sub(self.exchange)
    }

    pub fn overhead_fraction(&self) -> f64 {
        self.overhead().as_secs_f64() / self.wall.as_secs_f64().max(1e-12)
    }

    /// How parallel steps went: the threads and the share of the steps
    /// that used them.
    pub fn parallel_use(&self) -> String {
        if self.parallel_steps == 0 {
            return "every step on 1 thread".into();
        }
        format!(
            "{} threads for {:.0}% of the steps",
            self.threads,
            100.0 * self.parallel_steps as f64 / self.steps.max(1) as f64
        )
    }

    pub fn overhead_per_step(&self) -> Duration {
        self.overhead() / u32::try_from(self.steps.max(1)).unwrap_or(u32::MAX)
    }
}

fn ms(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s >= 1.0 {
        format!("{s:.3} s")
    } else {
        format!("{:.2} ms", s * 1e3)
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let wall = self.wall.as_secs_f64().max(1e-12);
        writeln!(
            f,
            "layout      {} ({}{})",
            self.layout,
            self.algorithm,
            if self.parallel {
                format!(", parallel: {}", self.parallel_use())
            } else {
                String::new()
            }
        )?;
        writeln!(
            f,
            "simulated   {:.3} s (t = {} .. {}) in {} steps of {} s",
            self.simulated(),
            self.start,
            self.end,
            self.steps,
            self.step
        )?;
        writeln!(
            f,
            "wall time   {} (+ {} set-up): {:.1}x real time",
            ms(self.wall),
            ms(self.init_wall),
            self.real_time_factor()
        )?;
        if self.step_phase.is_zero() && self.steps > 0 {
            // a Jacobi run shorter than the first timed step
            writeln!(
                f,
                "doStep      not timed: one Jacobi step in {} is timed, the first being step {}; \
                 this run took {}",
                crate::coupling::SAMPLE_EVERY,
                crate::coupling::SAMPLE_EVERY / 2 + 1,
                self.steps
            )?;
            if !self.exchange.is_zero() {
                writeln!(
                    f,
                    "fmu get/set {} ({:.1}%): the recorded rows' fmi2Get* calls",
                    ms(self.exchange),
                    100.0 * self.exchange.as_secs_f64() / wall
                )?;
            }
            return self.write_rest(f);
        }
        let per: Vec<String> = self
            .per_element
            .iter()
            .map(|(n, d)| format!("{n} {}", ms(*d)))
            .collect();
        writeln!(
            f,
            "doStep      {} ({:.1}%): {}",
            ms(self.step_phase),
            100.0 * self.step_phase.as_secs_f64() / wall,
            per.join(", ")
        )?;
        if !self.parallel || !self.exchange.is_zero() {
            writeln!(
                f,
                "fmu get/set {} ({:.1}%): the elements' fmi2Get*/fmi2Set* calls",
                ms(self.exchange),
                100.0 * self.exchange.as_secs_f64() / wall
            )?;
        }
        writeln!(
            f,
            "master      {} ({:.1}%), {:.3} us per step",
            ms(self.overhead()),
            100.0 * self.overhead_fraction(),
            self.overhead_per_step().as_secs_f64() * 1e6
        )?;
        self.write_rest(f)
    }
}

impl Summary {
    /// The rows, the stop, the hinges' gaps and the notes.
    fn write_rest(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "recorded    {} rows", self.rows)?;
        if let Some(s) = &self.stopped_by {
            writeln!(
                f,
                "stopped     at t = {} s by element '{}': it ended the simulation \
                 (fmi2DoStep returned fmi2Discard, fmi2Terminated is true); every element terminated",
                s.time, s.element
            )?;
        }
        for h in &self.hinges {
            writeln!(
                f,
                "hinge gap   {}: max {:.3} mm at t = {:.3} s ({:.3} mm after placement)",
                h.name,
                h.max_gap * 1e3,
                h.max_gap_time,
                h.initial_gap * 1e3
            )?;
        }
        for n in &self.notes {
            writeln!(f, "note        {n}")?;
        }
        Ok(())
    }
}
