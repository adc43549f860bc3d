//! The suite's numerical reference (a DOP853 run at 1e-12 checked by one at 1e-10, see
//! `stiff::bench::reference`) against closed forms: on the oscillator bank (16 independent
//! oscillators, ω = 1 … 1000 rad/s, exact solution) the pair's estimate must bound its true
//! error and meet the suite's 1e-8 m; a reference stopped by a deadline is marked capped and
//! never cached.

use std::time::Instant;

use stiff::bench::reference::{dop853_pair, max_distance, reference, reference_until, REFERENCE_TOLERANCE};
use stiff::bench::{find_case, ReferenceKind};

#[test]
fn the_dop853_pair_meets_the_closed_form_within_its_estimate() {
    let case = find_case("oscillator-bank").unwrap();
    let exact = case.scene.exact_positions(case.horizon).unwrap();
    let r = dop853_pair(&case, None).unwrap();
    assert_eq!(r.kind, ReferenceKind::Dop853Pair);
    assert!(!r.capped && r.converged, "{r:?}");
    let estimate = r.error_estimate.unwrap();
    let error = max_distance(&r.positions, &exact);
    // The estimate is the looser run's error; the fine run's is smaller (the estimate is an
    // upper bound), and both are below the suite's acceptance.
    assert!(error <= estimate, "true error {error:e} above the estimate {estimate:e}");
    assert!(estimate <= REFERENCE_TOLERANCE, "estimate {estimate:e}");
    // The check run is not the same run: its distance is not zero.
    assert!(estimate > 0.0);
}

#[test]
fn a_reference_past_its_deadline_is_capped_and_not_cached() {
    let case = find_case("chain-100-damped").unwrap();
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench-reference-capped");
    let _ = std::fs::remove_dir_all(&dir);
    let r = reference_until(&case, Some(&dir), Some(Instant::now())).unwrap();
    assert!(r.capped && !r.converged && r.positions.is_empty() && r.key.is_none(), "{r:?}");
    assert!(!dir.exists() || std::fs::read_dir(&dir).unwrap().next().is_none(), "a capped reference was cached");
    // Exact references ignore the deadline.
    let bank = find_case("oscillator-bank").unwrap();
    let exact = reference_until(&bank, Some(&dir), Some(Instant::now())).unwrap();
    assert!(!exact.capped && exact.kind == ReferenceKind::Exact);
    assert_eq!(reference(&bank, None).unwrap().positions, exact.positions);
}
