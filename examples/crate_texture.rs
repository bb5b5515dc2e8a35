//! Draws `assets/crate/crate.png`, the wood-crate texture of `scenes/textured_crates.ron`:
//! vertical planks with grain inside a darker frame and a diagonal brace. Procedural, so the
//! repository holds no image of unknown licence. Run `cargo run --example crate_texture`.

use image::{Rgba, RgbaImage};

const SIZE: u32 = 256;
const FRAME: f32 = 0.12;
const PLANKS: f32 = 5.0;

fn hash(n: u32) -> f32 {
    let mut x = n.wrapping_mul(0x9E37_79B9) ^ 0x85EB_CA6B;
    x ^= x >> 15;
    x = x.wrapping_mul(0x2C1B_3C6D);
    x ^= x >> 12;
    (x & 0xFFFF) as f32 / 65535.0
}

fn wood(u: f32, v: f32, seed: u32, along_v: bool) -> [f32; 3] {
    let (along, across) = if along_v { (v, u) } else { (u, v) };
    let grain = (across * 90.0 + (along * 7.0 + hash(seed) * 6.0).sin() * 1.5).sin() * 0.5 + 0.5;
    let tone = 0.85 + 0.3 * hash(seed.wrapping_add(7));
    let base = [0.62, 0.42, 0.22];
    base.map(|c| c * tone * (0.8 + 0.2 * grain))
}

fn main() {
    let image = RgbaImage::from_fn(SIZE, SIZE, |x, y| {
        let (u, v) = (
            (x as f32 + 0.5) / SIZE as f32,
            (y as f32 + 0.5) / SIZE as f32,
        );
        let inside = |t: f32| (FRAME..=1.0 - FRAME).contains(&t);
        let in_frame = !inside(u) || !inside(v);
        let on_brace = (u - v).abs() < FRAME * 0.7 && !in_frame;
        let rgb = if in_frame {
            let horizontal = !inside(v);
            wood(u, v, if horizontal { 100 } else { 200 }, !horizontal).map(|c| c * 0.75)
        } else if on_brace {
            wood(u + v, u - v, 300, false).map(|c| c * 0.9)
        } else {
            let plank = (u * PLANKS).floor() as u32;
            let seam = (u * PLANKS).fract() < 0.04;
            let rgb = wood(u, v, plank, true);
            if seam { rgb.map(|c| c * 0.45) } else { rgb }
        };
        let [r, g, b] = rgb.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
        Rgba([r, g, b, 255])
    });
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/crate/crate.png");
    image.save(path).expect("write crate.png");
    println!("wrote {path}");
}
