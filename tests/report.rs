//! `phong report` in CI-sized settings on the built-in scene: the ladder, its files and plot,
//! the drift and smoothing tables.

mod common;

use std::process::Command;

#[test]
fn the_quick_report_on_the_built_in_scene_writes_its_tables_and_plot() {
    let out = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["report", "--quick", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let markdown = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    for expected in [
        "MSAA 1, per-fragment",
        "MSAA 4, per-fragment",
        "MSAA 4, per-vertex",
        "1 spp",
        "4 spp",
        "16 spp",
        "80x60",
        "160x120",
    ] {
        assert!(markdown.contains(expected), "missing {expected:?}");
    }
    assert!(
        markdown.contains("| 10 | 1 |"),
        "the smoothing table reaches 10 s frames"
    );
    let csv = std::fs::read_to_string(out.path().join("ladder.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 2 * 7,
        "a header and seven rungs per size"
    );
    let svg = std::fs::read_to_string(out.path().join("error_vs_time.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("<circle"));
}

#[test]
fn the_ladder_converges_and_msaa_4_beats_msaa_1() {
    let scene = common::load(&phong::assets::source::builtin_scene_path());
    let plan = phong::report::LadderPlan {
        sizes: vec![(160, 120)],
        truth_samples_per_axis: 8,
        frames: 1,
    };
    let ladder = phong::report::error_ladder(&scene, &plan).unwrap();
    let rmse = |setting: &str| {
        ladder
            .rungs
            .iter()
            .find(|r| r.setting == setting)
            .unwrap()
            .whole
            .rmse
    };
    assert!(
        rmse("1 spp") > rmse("4 spp") && rmse("4 spp") > rmse("16 spp"),
        "the reference converges"
    );
    assert!(rmse("MSAA 4, per-fragment") < 0.5 * rmse("MSAA 1, per-fragment"));
    let msaa4 = ladder
        .rungs
        .iter()
        .find(|r| r.setting == "MSAA 4, per-fragment")
        .unwrap();
    assert!(
        msaa4.edges_masked.psnr_db >= 50.0,
        "{:?}",
        msaa4.edges_masked
    );
    let one_spp = ladder.rungs.iter().find(|r| r.setting == "1 spp").unwrap();
    assert!(
        msaa4.flip.mean < one_spp.flip.mean,
        "FLIP ranks MSAA 4 above one sample per pixel: {:?} vs {:?}",
        msaa4.flip,
        one_spp.flip
    );
}

#[test]
fn drift_after_a_simulated_year_is_within_1e_6_of_the_closed_form() {
    let scene = common::load(&common::repo().join("scenes/animated_cornell_box.ron"));
    let table = phong::report::drift_markdown(&scene);
    let year = table
        .lines()
        .find(|l| l.starts_with("| 1 year"))
        .expect("a row for a year");
    let cells: Vec<f64> = year
        .split('|')
        .skip(2)
        .take(2)
        .map(|c| c.trim().parse().unwrap())
        .collect();
    // The bounds the drift unit test sets from what the f64 clock achieves.
    assert!(cells[0] < 1e-8 && cells[1] < 2e-7, "{year}");
}
