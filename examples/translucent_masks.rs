//! Draws the two masks of `scenes/translucent.ron` into `assets/translucent/`: `disc.png`, a
//! grey disc with no alpha channel (a `map_d` read by its grey level), and `ring.png`, stripes
//! whose alpha channel holds a ring (one image as both `map_Kd` and `map_d`, read by its alpha).
//! Procedural, so the repository holds no image of unknown licence. Run
//! `cargo run --example translucent_masks`.

use image::{Rgba, RgbaImage};

const SIZE: u32 = 64;

/// How far the texel's centre lies from the image's, in texels.
fn from_centre(x: u32, y: u32) -> f32 {
    let centre = SIZE as f32 / 2.0;
    (x as f32 + 0.5 - centre).hypot(y as f32 + 0.5 - centre)
}

fn main() {
    let folder = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/translucent");
    let disc = RgbaImage::from_fn(SIZE, SIZE, |x, y| {
        let grey = if from_centre(x, y) < 0.38 * SIZE as f32 {
            230
        } else {
            20
        };
        Rgba([grey, grey, grey, 255])
    });
    let ring = RgbaImage::from_fn(SIZE, SIZE, |x, y| {
        let r = from_centre(x, y) / SIZE as f32;
        let alpha = if (0.19..0.44).contains(&r) { 255 } else { 0 };
        let stripe = if x % 16 < 8 { 250 } else { 90 };
        Rgba([stripe, 120, 255 - stripe, alpha])
    });
    for (name, image) in [("disc.png", disc), ("ring.png", ring)] {
        let path = format!("{folder}/{name}");
        image.save(&path).expect("the assets folder is writable");
        println!("wrote {path}");
    }
}
