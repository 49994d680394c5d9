//! Phase timings on standard error, for finding where a large build or solve spends its time:
//! `SENSYNTH_TIMINGS=1` prints one line per phase of the product and the solver (wall-clock
//! seconds), `0` or unset prints nothing.

use std::sync::OnceLock;
use std::time::Instant;

fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| std::env::var("SENSYNTH_TIMINGS").is_ok_and(|v| v.trim() == "1"))
}

/// A stopwatch over consecutive phases of one computation.
pub struct Phases {
    what: &'static str,
    last: Option<Instant>,
}

impl Phases {
    /// Start timing the phases of `what` (no clock is read when timings are off).
    pub fn start(what: &'static str) -> Self {
        Phases {
            what,
            last: enabled().then(Instant::now),
        }
    }

    /// End the current phase, called `label`, and start the next.
    pub fn done(&mut self, label: &str) {
        if let Some(t) = self.last {
            eprintln!(
                "sensynth: {}: {label}: {:.3} s",
                self.what,
                t.elapsed().as_secs_f64()
            );
            self.last = Some(Instant::now());
        }
    }
}

/// Check a value of `SENSYNTH_TIMINGS` (see [`crate::parallel::check_environment`]).
pub(crate) fn check(value: Option<&str>) -> crate::error::Result<()> {
    match value.map(str::trim) {
        None | Some("0") | Some("1") => Ok(()),
        Some(v) => Err(crate::error::Error::invalid(format!(
            "SENSYNTH_TIMINGS={v:?}: expected 1 (print phase timings) or 0"
        ))),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn values_are_checked() {
        for ok in [None, Some("0"), Some("1"), Some(" 1 ")] {
            assert!(super::check(ok).is_ok());
        }
        let e = super::check(Some("yes")).unwrap_err().to_string();
        assert!(e.contains("SENSYNTH_TIMINGS"), "{e}");
    }
}
