//! Where a thing is: its transform (scale, rotate, translate, as the original program built it
//! with glm) and the matrices a part is drawn with, worked out once when the transform changes.
//!
//! Positions are f64 from the scene file to the GPU's door: a scene a billion units from the
//! origin keeps the precision it has at the origin, because what reaches f32 is always a
//! position relative to the camera (see `render`'s shader), never the raw world position. The
//! rotation and scale, which do not grow with distance, are f32.

use bevy_ecs::component::Component;
use glam::{DMat3, DMat4, DVec3, Mat3, Quat, Vec3};

/// `v`'s unit direction, for any finite non-zero `v` (NaN for zero): scaled to a largest
/// component of 1 first, since the length of (1e-200, 0, 0) or (1e300, 0, 0) underflows or
/// overflows an f64 and `normalize` alone gives NaN.
pub fn unit_direction(v: DVec3) -> DVec3 {
    (v / v.abs().max_element()).normalize()
}

/// Scale, then rotate, then translate: the model matrix is T·R·S, as the original program built
/// it with glm.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub translation: DVec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            translation: DVec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        }
    }
}

impl Transform {
    pub fn from_translation(translation: DVec3) -> Self {
        Self {
            translation,
            ..Self::default()
        }
    }

    /// The 3x3 part, rotation · scale.
    pub fn linear(&self) -> Mat3 {
        Mat3::from_quat(self.rotation) * Mat3::from_diagonal(self.scale)
    }

    /// The whole model matrix, in f64.
    pub fn matrix(&self) -> DMat4 {
        DMat4::from_scale_rotation_translation(
            self.scale.as_dvec3(),
            self.rotation.as_dquat(),
            self.translation,
        )
    }
}

/// The matrices a part is drawn with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawMatrices {
    /// The model matrix's 3x3 part (rotation · scale).
    pub linear: Mat3,
    /// Where the part's origin is, in f64.
    pub translation: DVec3,
    /// The model matrix flips handedness (an odd number of negative scales): front faces wind
    /// the other way on screen.
    pub mirrored: bool,
}

/// Why a transform cannot be drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SingularTransform {
    #[error("the model matrix is not finite")]
    NotFinite,
    #[error("the model matrix is singular (a zero or near-zero scale): normals are undefined")]
    Singular,
}

impl DrawMatrices {
    /// How flat the 3x3 part may be, as |det| over the product of its column lengths (1 for a
    /// rotation times any scale, 0 when a scale is zero), before normals are called undefined.
    const MIN_VOLUME_RATIO: f64 = 1e-9;

    pub fn of(transform: &Transform) -> Result<Self, SingularTransform> {
        let linear = transform.linear();
        if !(linear.is_finite() && transform.translation.is_finite()) {
            return Err(SingularTransform::NotFinite);
        }
        // The normal matrix, transpose(inverse(linear)), is made from `linear` where it is
        // used (the vertex stage, the reference); here only whether it exists.
        let exact = linear.as_dmat3();
        let det = exact.determinant();
        let column_product = exact.x_axis.length() * exact.y_axis.length() * exact.z_axis.length();
        if !(column_product > 0.0 && det.abs() / column_product > Self::MIN_VOLUME_RATIO) {
            return Err(SingularTransform::Singular);
        }
        Ok(Self {
            linear,
            translation: transform.translation,
            mirrored: det < 0.0,
        })
    }

    /// The model matrix, in f64.
    pub fn model(&self) -> DMat4 {
        DMat4::from_mat3_translation(self.linear.as_dmat3(), self.translation)
    }

    /// The 3x3 part, in f64.
    pub fn linear_f64(&self) -> DMat3 {
        self.linear.as_dmat3()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_odd_number_of_negative_scales_mirrors() {
        let mirror = Transform {
            scale: Vec3::new(-1.0, 1.0, 1.0),
            ..Transform::default()
        };
        assert!(DrawMatrices::of(&mirror).unwrap().mirrored);
        let twice = Transform {
            scale: Vec3::new(-1.0, -2.0, 1.0),
            ..Transform::default()
        };
        assert!(!DrawMatrices::of(&twice).unwrap().mirrored);
    }

    #[test]
    fn singular_and_nan_transforms_are_refused_tiny_and_huge_scales_are_not() {
        let flat = Transform {
            scale: Vec3::new(1.0, 0.0, 1.0),
            ..Transform::default()
        };
        assert_eq!(DrawMatrices::of(&flat), Err(SingularTransform::Singular));
        assert_eq!(
            DrawMatrices::of(&Transform::from_translation(DVec3::new(f64::NAN, 0.0, 0.0))),
            Err(SingularTransform::NotFinite)
        );
        for s in [1e-7, 1e7] {
            let scaled = Transform {
                scale: Vec3::splat(s),
                ..Transform::default()
            };
            assert!(DrawMatrices::of(&scaled).is_ok(), "scale {s}");
        }
    }
}
