//! [`RejectLog`]: rate-limited warnings about refused input.
//!
//! A peer that floods a key with garbage must not flood the logs too. Every refusal is
//! counted per source; the first refusal of a source is logged (for at most
//! [`MAX_SOURCES_LOGGED`] sources), the rest go into one summary line per period.

use std::collections::BTreeMap;
use std::fmt::Display;
use std::time::{Duration, Instant};

/// At most this many sources get a line of their own; later ones only appear in summaries.
pub const MAX_SOURCES_LOGGED: usize = 8;

/// At most this many sources are counted by name; the rest are counted under [`OTHER`].
pub const MAX_SOURCES_COUNTED: usize = 256;

/// The source name that counts refusals from sources beyond [`MAX_SOURCES_COUNTED`].
pub const OTHER: &str = "(other sources)";

/// Default period between two summary lines.
pub const SUMMARY_PERIOD: Duration = Duration::from_secs(10);

/// Counts refused input per source and logs a bounded number of lines about it.
///
/// Lines per period: at most one summary, plus one line for each of the first
/// [`MAX_SOURCES_LOGGED`] sources ever seen.
#[derive(Debug)]
pub struct RejectLog {
    what: &'static str,
    period: Duration,
    counts: BTreeMap<String, u64>,
    total: u64,
    sources_logged: usize,
    since_summary: u64,
    last_summary: Instant,
    lines: u64,
}

impl RejectLog {
    /// A log for refused `what` (e.g. `"input"`, `"policy snapshot"`), summarizing every
    /// [`SUMMARY_PERIOD`].
    pub fn new(what: &'static str) -> RejectLog {
        RejectLog::with_period(what, SUMMARY_PERIOD)
    }

    /// As [`RejectLog::new`], with another summary period.
    pub fn with_period(what: &'static str, period: Duration) -> RejectLog {
        RejectLog {
            what,
            period,
            counts: BTreeMap::new(),
            total: 0,
            sources_logged: 0,
            since_summary: 0,
            last_summary: Instant::now(),
            lines: 0,
        }
    }

    /// Counts one refusal from `source`, logging it if it is the source's first (and fewer
    /// than [`MAX_SOURCES_LOGGED`] sources were logged) or a summary is due.
    pub fn reject(&mut self, source: &str, reason: &dyn Display) {
        self.total += 1;
        self.since_summary += 1;
        let first = !self.counts.contains_key(source);
        let name = if first && self.counts.len() >= MAX_SOURCES_COUNTED { OTHER } else { source };
        *self.counts.entry(name.to_string()).or_insert(0) += 1;
        if first && self.sources_logged < MAX_SOURCES_LOGGED {
            self.sources_logged += 1;
            self.since_summary -= 1;
            self.lines += 1;
            tracing::warn!(
                %source,
                "rejected {} (more from this source are counted, summarized every {:?}): {reason}",
                self.what,
                self.period
            );
        } else if self.last_summary.elapsed() >= self.period {
            self.summarize();
        }
    }

    /// Logs the refusals not yet logged, if any (call at the end of a run).
    pub fn flush(&mut self) {
        if self.since_summary > 0 {
            self.summarize();
        }
    }

    fn summarize(&mut self) {
        let secs = self.last_summary.elapsed().as_secs_f64();
        let top = self.counts.iter().max_by_key(|(_, &n)| n).map(|(s, n)| format!("{s} ({n})")).unwrap_or_default();
        tracing::warn!(
            "{} more rejected {} in the last {secs:.0} s; {} in all from {} sources, most from {top}",
            self.since_summary,
            self.what,
            self.total,
            self.counts.len()
        );
        self.lines += 1;
        self.since_summary = 0;
        self.last_summary = Instant::now();
    }

    /// Refusals per source so far (sources beyond [`MAX_SOURCES_COUNTED`] under [`OTHER`]).
    pub fn counts(&self) -> &BTreeMap<String, u64> {
        &self.counts
    }

    /// Refusals so far.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Lines logged so far.
    pub fn lines(&self) -> u64 {
        self.lines
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flood_logs_a_bounded_number_of_lines() {
        let mut log = RejectLog::with_period("input", Duration::from_millis(20));
        let start = Instant::now();
        let mut n = 0u64;
        while start.elapsed() < Duration::from_millis(200) {
            log.reject(&format!("src-{}", n % 1000), &"garbage");
            n += 1;
        }
        log.flush();
        assert_eq!(log.total(), n);
        assert_eq!(log.counts().values().sum::<u64>(), n);
        assert!(log.counts().len() <= MAX_SOURCES_COUNTED + 1);
        if n > 1000 {
            assert!(log.counts().contains_key(OTHER));
        }
        // 8 first lines, one summary per 20 ms over ~200 ms, the final flush.
        assert!(log.lines() <= MAX_SOURCES_LOGGED as u64 + 12, "{} lines", log.lines());
        assert!(log.lines() > MAX_SOURCES_LOGGED as u64, "summaries were written");
    }

    #[test]
    fn one_source_is_logged_once_then_counted() {
        let mut log = RejectLog::new("policy snapshot");
        for _ in 0..100 {
            log.reject("trgail/r/policy", &"bad magic");
        }
        assert_eq!(log.lines(), 1);
        assert_eq!(log.counts()["trgail/r/policy"], 100);
        log.flush();
        assert_eq!(log.lines(), 2);
        log.flush();
        assert_eq!(log.lines(), 2, "nothing new to summarize");
    }
}
