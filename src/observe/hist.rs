//! The service's histograms: fixed buckets counted in atomics, rendered beside the exporter's
//! counters and gauges.
//!
//! Not the exporter's own histograms: those keep every observation until the next scrape
//! reads them, about 60 bytes per request, so a server that nobody scraped grew by megabytes a
//! second under load, without bound. Here a series is its bucket counts and its sum, whatever
//! the traffic, and an observation is two atomic additions.

use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use super::Door;

/// One histogram metric: its name, help text and bucket bounds, and its series (one per door
/// and operation seen so far).
pub(crate) struct Family {
    name: &'static str,
    help: &'static str,
    /// Counted units per rendered unit (durations are counted in nanoseconds and rendered in
    /// seconds: 10⁹). A division of whole numbers, so a bound renders as its shortest decimal.
    per_unit: f64,
    /// Upper bounds, inclusive, ascending, in counted units.
    bounds: Box<[u64]>,
    /// Each bound as its `le` label.
    les: Box<[String]>,
    /// Labels from fixed sets only, so this stays small: at most doors × operation labels.
    series: Mutex<Vec<(Door, &'static str, &'static Series)>>,
}

/// One series: a count per bucket (not cumulative; the last is above every bound) and the sum
/// of the observations, in counted units.
pub(crate) struct Series {
    bounds: &'static [u64],
    counts: Box<[AtomicU64]>,
    sum: AtomicU64,
}

impl Series {
    pub(crate) fn record(&self, value: u64) {
        let i = self.bounds.partition_point(|b| *b < value);
        self.counts[i].fetch_add(1, Ordering::Relaxed);
        self.sum.fetch_add(value, Ordering::Relaxed);
    }
}

impl Family {
    /// `count` bounds `start`, `start × factor`, …, in counted units, of which `per_unit` make
    /// one rendered unit.
    #[must_use]
    pub(crate) fn new(
        name: &'static str,
        help: &'static str,
        per_unit: f64,
        start: u64,
        factor: u64,
        count: u32,
    ) -> Family {
        let bounds: Box<[u64]> = (0..count).map(|i| start * factor.pow(i)).collect();
        #[allow(clippy::cast_precision_loss)]
        let les = bounds.iter().map(|b| format!("{}", *b as f64 / per_unit)).collect();
        Family { name, help, per_unit, bounds, les, series: Mutex::new(Vec::new()) }
    }

    /// The series of `door` and `op`, made the first time it is asked for. Callers keep what
    /// this gives: it takes a lock.
    pub(crate) fn series(&'static self, door: Door, op: &'static str) -> &'static Series {
        let mut all = self.series.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((_, _, s)) = all.iter().find(|(d, o, _)| *d == door && *o == op) {
            return s;
        }
        let counts = (0..=self.bounds.len()).map(|_| AtomicU64::new(0)).collect();
        let s: &'static Series =
            Box::leak(Box::new(Series { bounds: &self.bounds, counts, sum: AtomicU64::new(0) }));
        all.push((door, op, s));
        s
    }

    /// The Prometheus text of this family (nothing while it has no series), each series's
    /// buckets cumulative as the format wants.
    pub(crate) fn render(&self, out: &mut String) {
        let mut all = self.series.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone();
        if all.is_empty() {
            return;
        }
        all.sort_by_key(|(d, o, _)| (d.as_str(), *o));
        let name = self.name;
        let _ = write!(out, "# HELP {name} {}\n# TYPE {name} histogram\n", self.help);
        for (door, op, s) in all {
            let labels = format!("door=\"{}\",op=\"{op}\"", door.as_str());
            let mut total = 0u64;
            for (i, le) in self.les.iter().map(String::as_str).chain(["+Inf"]).enumerate() {
                total += s.counts[i].load(Ordering::Relaxed);
                let _ = writeln!(out, "{name}_bucket{{{labels},le=\"{le}\"}} {total}");
            }
            #[allow(clippy::cast_precision_loss)]
            let sum = s.sum.load(Ordering::Relaxed) as f64 / self.per_unit;
            let _ = write!(out, "{name}_sum{{{labels}}} {sum}\n{name}_count{{{labels}}} {total}\n");
        }
        out.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(text: &str, line_start: &str) -> f64 {
        let line = text.lines().find(|l| l.starts_with(line_start)).expect(line_start);
        line.rsplit(' ').next().and_then(|v| v.parse().ok()).expect(line)
    }

    #[test]
    fn buckets_are_inclusive_cumulative_and_summed() {
        static F: std::sync::LazyLock<Family> =
            std::sync::LazyLock::new(|| Family::new("t_seconds", "help", 1e9, 1000, 10, 3));
        let s = F.series(Door::Http, "multiply");
        assert!(std::ptr::eq(s, F.series(Door::Http, "multiply")), "one series per label pair");
        // 1 µs, 10 µs and 100 µs bounds: a value on a bound is inside it.
        for v in [999, 1000, 1001, 10_000, 100_000, 100_001, 5_000_000] {
            s.record(v);
        }
        F.series(Door::Grpc, "multiply").record(1);
        let mut text = String::new();
        F.render(&mut text);
        let l = r#"door="http",op="multiply""#;
        assert_eq!(value(&text, &format!("t_seconds_bucket{{{l},le=\"0.000001\"}}")), 2.0);
        assert_eq!(value(&text, &format!("t_seconds_bucket{{{l},le=\"0.00001\"}}")), 4.0);
        assert_eq!(value(&text, &format!("t_seconds_bucket{{{l},le=\"0.0001\"}}")), 5.0);
        assert_eq!(value(&text, &format!("t_seconds_bucket{{{l},le=\"+Inf\"}}")), 7.0);
        assert_eq!(value(&text, &format!("t_seconds_count{{{l}}}")), 7.0);
        let sum = value(&text, &format!("t_seconds_sum{{{l}}}"));
        assert!((sum - 5_213_001e-9).abs() < 1e-15, "{sum}");
        assert_eq!(value(&text, r#"t_seconds_count{door="grpc",op="multiply"}"#), 1.0);
        assert_eq!(text.matches("# TYPE t_seconds histogram").count(), 1, "{text}");
    }
}
