//! Draws the two maps of `scenes/normal_maps.ron` into `assets/normal_maps/`: `bumps.png`, a
//! tangent-space normal map of a field of round bumps and dips (each texel the normal of the
//! relief `sin(2π·4u)·sin(2π·4v)`, worked out exactly), and `grooves.png`, a height map of grooves running across u, which `bump` makes a
//! normal map at load. Procedural, so the repository holds no image of unknown licence. Run
//! `cargo run --example normal_maps`.

use image::{Rgba, RgbaImage};

const SIZE: u32 = 128;
/// Bumps (and as many dips) across and up the map.
const WAVES: f32 = 4.0;
/// The relief's height: its steepest slope is 45°.
const DEPTH: f32 = 1.0 / (std::f32::consts::TAU * WAVES);

/// A unit vector as a normal map stores it: −1..1 as 0..255.
fn encoded(n: [f32; 3]) -> Rgba<u8> {
    let c = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
    Rgba([c(n[0]), c(n[1]), c(n[2]), 255])
}

fn main() {
    let folder = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/normal_maps");
    let bumps = RgbaImage::from_fn(SIZE, SIZE, |x, y| {
        // Rows run down the image, v up it.
        let u = (x as f32 + 0.5) / SIZE as f32;
        let v = 1.0 - (y as f32 + 0.5) / SIZE as f32;
        let (across, up) = (
            std::f32::consts::TAU * WAVES * u,
            std::f32::consts::TAU * WAVES * v,
        );
        // The relief DEPTH · sin(across) · sin(up): its slopes along u and v.
        let k = DEPTH * std::f32::consts::TAU * WAVES;
        let (along_u, along_v) = (k * across.cos() * up.sin(), k * across.sin() * up.cos());
        let length = (along_u * along_u + along_v * along_v + 1.0).sqrt();
        encoded([-along_u / length, -along_v / length, 1.0 / length])
    });
    let grooves = RgbaImage::from_fn(SIZE, SIZE, |x, _| {
        let u = (x as f32 + 0.5) / SIZE as f32;
        let height = 0.5 + 0.5 * (u * 6.0 * std::f32::consts::TAU).cos();
        let grey = (height * 255.0).round() as u8;
        Rgba([grey, grey, grey, 255])
    });
    for (name, image) in [("bumps.png", bumps), ("grooves.png", grooves)] {
        let path = format!("{folder}/{name}");
        image.save(&path).expect("the assets folder is writable");
        println!("wrote {path}");
    }
}
