//! The stability suite: stiff and extreme inputs, each of which must either render with every
//! component and every pixel finite and as its `handling` says, or be refused with a clear error.
//! Pixels are read from a 32-bit float target, so a NaN or infinity cannot hide in an 8-bit
//! clamp, and every render is held to the f64 reference (`crate::reference`) off its
//! silhouettes, besides the case's own claim checked against an exact value.
//!
//! One table: `tests/stability.rs` makes a test of each case, `phong report --stability` prints
//! them as rows, in the order [`cases`] lists them. Each case is a function in the file of what
//! it stresses: `meshes` (faces and normals as files give them, and no mesh at all),
//! `coordinates` (extreme sizes, distances, aspect and depth range, and shadows at both
//! extremes), `lighting` (shininess, and lights at extreme places, strengths and counts),
//! `transforms` (singular, mirrored, stretched and NaN transforms, and an animation's pose after
//! 1e9 s) and `camera` (views it cannot take, and its smoothing over extreme frame times).
//! `probe` is the harness they run on.

mod camera;
mod coordinates;
mod lighting;
mod meshes;
mod probe;
mod transforms;

use std::fmt::Write as _;

use crate::render::Gpu;

/// One extreme input and what the engine must do with it.
pub struct Case {
    pub name: &'static str,
    /// What the engine does here, and why (the guard, clamp or check that handles it): what the
    /// case checks.
    pub handling: &'static str,
    run: fn(&Gpu) -> Result<String, String>,
}

pub struct CaseResult {
    pub name: &'static str,
    pub handling: &'static str,
    pub passed: bool,
    /// What happened: the render's numbers, or the error the input got.
    pub outcome: String,
}

/// Runs `case` on `gpu`: the cases of one run share a device, as every renderer of a process
/// does.
pub fn run(case: &Case, gpu: &Gpu) -> CaseResult {
    let (passed, outcome) = match (case.run)(gpu) {
        Ok(outcome) => (true, outcome),
        Err(failure) => (false, failure),
    };
    CaseResult {
        name: case.name,
        handling: case.handling,
        passed,
        outcome,
    }
}

pub fn markdown(results: &[CaseResult]) -> String {
    let mut out =
        String::from("| case | result | outcome | handling |\n| --- | --- | --- | --- |\n");
    for r in results {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            r.name,
            if r.passed { "pass" } else { "FAIL" },
            r.outcome.replace('|', "\\|").replace('\n', " "),
            r.handling
        );
    }
    out
}

/// Every case, in the order the suite reports them.
pub fn cases() -> Vec<Case> {
    vec![
        meshes::degenerate_triangles(),
        meshes::zero_and_nan_normals(),
        meshes::non_planar_and_concave_polygons(),
        coordinates::huge_coordinates(),
        coordinates::tiny_coordinates(),
        coordinates::far_from_the_origin(),
        coordinates::extreme_aspect_ratio(),
        coordinates::wide_depth_range(),
        coordinates::shadows_at_extreme_scale(),
        lighting::shininess_zero(),
        lighting::shininess_huge(),
        lighting::light_on_a_surface(),
        lighting::light_inside_an_object(),
        lighting::light_at_the_camera(),
        lighting::zero_light_intensity(),
        lighting::huge_light_intensity(),
        transforms::zero_scale(),
        transforms::negative_scale(),
        transforms::non_uniform_scale(),
        transforms::singular_matrix(),
        transforms::nan_in_a_transform(),
        camera::eye_equal_to_target(),
        camera::up_parallel_to_the_view(),
        camera::fov_zero(),
        camera::fov_179(),
        camera::smoothing_over_extreme_frame_times(),
        transforms::animation_at_a_billion_seconds(),
        meshes::empty_scene(),
        lighting::ten_thousand_lights(),
    ]
}
