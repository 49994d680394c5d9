//! How many threads a parallel pass may use: the available cores, at most 8 (past that the
//! passes here are bound by memory bandwidth, not cores), or `SENSYNTH_THREADS` when set, or
//! what [`set_threads`] set last (a cluster worker sharing a node, a sweep's worker processes,
//! a measurement that must not depend on a second core). Results never depend on it.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Set by [`set_threads`]; 0: not set.
static CHOSEN: AtomicUsize = AtomicUsize::new(0);

/// Worker threads for a parallel pass.
pub fn threads() -> usize {
    static DEFAULT: OnceLock<usize> = OnceLock::new();
    match CHOSEN.load(Ordering::Relaxed) {
        0 => *DEFAULT.get_or_init(|| {
            let cores = std::thread::available_parallelism().map_or(1, |t| t.get());
            from_setting(std::env::var("SENSYNTH_THREADS").ok().as_deref(), cores)
        }),
        t => t,
    }
}

/// Use `threads` threads (1 to 64) in the parallel passes from now on, in this process;
/// `None`: back to the default (`SENSYNTH_THREADS`, else the cores).
pub fn set_threads(threads: Option<i64>) -> crate::error::Result<()> {
    match threads {
        None => CHOSEN.store(0, Ordering::Relaxed),
        Some(t @ 1..=64) => CHOSEN.store(t as usize, Ordering::Relaxed),
        Some(t) => {
            return Err(crate::error::Error::invalid(format!(
                "set_threads(): {t} threads; expected 1 to 64 (or None for the default)"
            )))
        }
    }
    Ok(())
}

/// The thread count for the setting `value` of `SENSYNTH_THREADS` on `cores` cores: a
/// positive number is taken as it is (capped at 64), anything else (unset, empty, `0`, not a
/// number) means the cores, at most 8.
fn from_setting(value: Option<&str>, cores: usize) -> usize {
    match value.map(str::trim).and_then(|v| v.parse::<usize>().ok()) {
        Some(t) if t > 0 => t.min(64),
        _ => cores.clamp(1, 8),
    }
}

/// Check the environment variables the core reads (`SENSYNTH_THREADS`, `SENSYNTH_PRODUCT`,
/// `SENSYNTH_TIMINGS`), so that a misspelt setting is an error when the library loads instead
/// of being ignored.
pub fn check_environment() -> crate::error::Result<()> {
    check_settings(
        std::env::var("SENSYNTH_THREADS").ok().as_deref(),
        std::env::var("SENSYNTH_PRODUCT").ok().as_deref(),
    )?;
    crate::timing::check(std::env::var("SENSYNTH_TIMINGS").ok().as_deref())
}

fn check_settings(threads: Option<&str>, product: Option<&str>) -> crate::error::Result<()> {
    use crate::error::Error;
    if let Some(v) = threads {
        if !matches!(v.trim().parse::<usize>(), Ok(1..=64)) {
            return Err(Error::invalid(format!(
                "SENSYNTH_THREADS={v:?}: expected a number of threads from 1 to 64"
            )));
        }
    }
    if let Some(v) = product {
        if !matches!(v, "explicit" | "implicit" | "auto") {
            return Err(Error::invalid(format!(
                "SENSYNTH_PRODUCT={v:?}: expected explicit, implicit or auto"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{check_settings, from_setting, set_threads, threads};

    #[test]
    fn threads_can_be_set_and_reset() {
        let default = threads();
        set_threads(Some(3)).unwrap();
        assert_eq!(threads(), 3);
        for bad in [0, -1, 65] {
            let e = set_threads(Some(bad)).unwrap_err().to_string();
            assert!(e.contains(&format!("{bad} threads")), "{e}");
            assert_eq!(threads(), 3);
        }
        set_threads(None).unwrap();
        assert_eq!(threads(), default);
    }

    #[test]
    fn settings_are_checked() {
        assert!(check_settings(None, None).is_ok());
        assert!(check_settings(Some("2"), Some("implicit")).is_ok());
        for bad in ["0", "65", "many", ""] {
            let e = check_settings(Some(bad), None).unwrap_err().to_string();
            assert!(e.contains("SENSYNTH_THREADS"), "{e}");
        }
        let e = check_settings(None, Some("stored"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("SENSYNTH_PRODUCT") && e.contains("implicit"),
            "{e}"
        );
    }

    #[test]
    fn the_setting_overrides_the_cores() {
        assert_eq!(from_setting(None, 2), 2);
        assert_eq!(from_setting(None, 32), 8);
        assert_eq!(from_setting(Some("1"), 2), 1);
        assert_eq!(from_setting(Some(" 3 "), 2), 3);
        assert_eq!(from_setting(Some("1000"), 2), 64);
        assert_eq!(from_setting(Some("0"), 4), 4);
        assert_eq!(from_setting(Some("many"), 4), 4);
        assert_eq!(from_setting(Some(""), 0), 1);
    }
}
