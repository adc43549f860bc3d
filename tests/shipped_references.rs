//! The references shipped in `data/bench-references/` (read by `stiff bench` before its cache,
//! so that a first run of the full suite does not spend its budget on them): one valid file per
//! case without a closed form, equal to what the DOP853 pair computes today, and a file that
//! was tampered with is not trusted.
//!
//! When a scene, the crate version or the reference method changes, the keys change and the
//! first test fails: regenerate with
//! `cargo run --release -- bench --suite full --references-only --no-shipped --out bench-out`
//! and copy `bench-out/cache/ref-*.json` into `data/bench-references/`.

use std::path::PathBuf;

use stiff::bench::reference::{cache_key, dop853_pair, file_name, max_distance, shipped_reference};
use stiff::bench::{all_cases, find_case};

fn shipped_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data").join("bench-references")
}

#[test]
fn every_numerical_reference_of_the_full_suite_is_shipped() {
    let dirs = [shipped_dir()];
    let mut missing = Vec::new();
    for case in all_cases() {
        let Some(key) = cache_key(&case) else { continue };
        match shipped_reference(&case, &dirs) {
            Some(r) => assert!(r.from_cache && r.key.as_deref() == Some(key.as_str()), "{}: {r:?}", case.name),
            None => missing.push(format!("{} ({})", case.name, file_name(&key))),
        }
    }
    assert!(missing.is_empty(), "no valid shipped reference for {missing:?}: regenerate them (see this file's docs)");
}

#[test]
fn a_shipped_reference_is_what_the_method_computes() {
    // The cheapest numerical case to recompute in the test profile.
    let case = find_case("chain-100-damped").unwrap();
    let shipped = shipped_reference(&case, &[shipped_dir()]).expect("shipped (see the test above)");
    let fresh = dop853_pair(&case, None).unwrap();
    // The same deterministic runs: equal up to the rounding differences of another platform,
    // far below the reference's own estimate.
    let distance = max_distance(&shipped.positions, &fresh.positions);
    let estimate = fresh.error_estimate.unwrap();
    assert!(
        distance <= 1e-3 * estimate.max(1e-12),
        "shipped and fresh differ by {distance:e} m (estimate {estimate:e})"
    );
    assert_eq!(shipped.converged, fresh.converged);
}

#[test]
fn a_tampered_shipped_reference_is_not_trusted() {
    let case = find_case("chain-100-damped").unwrap();
    let key = cache_key(&case).unwrap();
    let text = std::fs::read_to_string(shipped_dir().join(file_name(&key))).unwrap();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("tampered-references");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(file_name(&key));
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    type Tamper = Box<dyn Fn(&mut serde_json::Value)>;
    let tamperings: [(&str, Tamper); 4] = [
        ("another key", Box::new(|d| d["key"] = "0000000000000000".into())),
        ("a particle fewer", Box::new(|d| drop(d["positions"].as_array_mut().unwrap().pop()))),
        ("a non-finite position", Box::new(|d| d["positions"][3][1] = serde_json::Value::Null)),
        ("marked capped", Box::new(|d| d["capped"] = true.into())),
    ];
    for (what, tamper) in &tamperings {
        let mut bad = doc.clone();
        tamper(&mut bad);
        std::fs::write(&path, serde_json::to_string(&bad).unwrap()).unwrap();
        assert!(shipped_reference(&case, std::slice::from_ref(&dir)).is_none(), "{what}: trusted");
    }
    std::fs::write(&path, "{ not json").unwrap();
    assert!(shipped_reference(&case, std::slice::from_ref(&dir)).is_none(), "unparsable file trusted");
    doc["steps"] = 1.into();
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    assert!(shipped_reference(&case, &[dir]).is_some(), "an intact file (other step count) is read");
}
