//! Every stiff or extreme case renders finite and sensible, or is refused with a clear error.

use phong::report::stability;

#[test]
fn every_stability_case_passes() {
    let results: Vec<_> = stability::cases().iter().map(stability::run).collect();
    assert!(results.len() >= 25);
    let failures: Vec<String> = results
        .iter()
        .filter(|r| !r.passed)
        .map(|r| format!("{}: {}", r.name, r.outcome))
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
