//! Where a thing is: its transform (scale, rotate, translate, as the original program built it
//! with glm) and the matrices a part is drawn with, worked out once when the transform changes.

use bevy_ecs::component::Component;
use glam::{Mat3, Mat4, Quat, Vec3};

/// Scale, then rotate, then translate: the model matrix is T·R·S, as the original program built
/// it with glm.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        }
    }
}

impl Transform {
    pub fn from_translation(translation: Vec3) -> Self {
        Self {
            translation,
            ..Self::default()
        }
    }

    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// The matrices a part is drawn with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawMatrices {
    pub model: Mat4,
    /// Inverse-transpose of the model matrix's 3x3, scaled so its largest entry is 1 (normals
    /// are normalised after it, so only its direction matters and tiny scales cannot overflow).
    pub normal: Mat3,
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

    pub fn from_model(model: Mat4) -> Result<Self, SingularTransform> {
        if !model.is_finite() {
            return Err(SingularTransform::NotFinite);
        }
        let linear = Mat3::from_mat4(model).as_dmat3();
        let det = linear.determinant();
        let column_product =
            linear.x_axis.length() * linear.y_axis.length() * linear.z_axis.length();
        if !(column_product > 0.0 && det.abs() / column_product > Self::MIN_VOLUME_RATIO) {
            return Err(SingularTransform::Singular);
        }
        let normal = linear.inverse().transpose();
        let largest = normal
            .to_cols_array()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        Ok(Self {
            model,
            normal: (normal * (1.0 / largest)).as_mat3(),
            mirrored: det < 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn transformed_normal(m: &DrawMatrices, n: Vec3) -> Vec3 {
        (m.normal * n).normalize()
    }

    #[test]
    fn normal_matrix_keeps_normals_perpendicular_under_non_uniform_scale() {
        let transform = Transform {
            scale: Vec3::new(4.0, 1.0, 0.5),
            rotation: Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
            translation: Vec3::new(1.0, -2.0, 3.0),
        };
        let m = DrawMatrices::from_model(transform.matrix()).unwrap();
        assert!(!m.mirrored);
        // The plane x + y + z = 0 holds the tangents t1, t2 and has normal (1, 1, 1).
        let (t1, t2, n) = (
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, -1.0),
            Vec3::ONE,
        );
        let world_n = transformed_normal(&m, n);
        for t in [t1, t2] {
            let world_t = m.model.transform_vector3(t).normalize();
            assert!(world_n.dot(world_t).abs() < 1e-6, "{world_n} · {world_t}");
        }
    }

    #[test]
    fn negative_scale_mirrors_and_keeps_the_outward_normal() {
        let mirror = Transform {
            scale: Vec3::new(-1.0, 1.0, 1.0),
            ..Transform::default()
        };
        let m = DrawMatrices::from_model(mirror.matrix()).unwrap();
        assert!(m.mirrored);
        // A face pointing +x now points -x: its normal must follow the geometry.
        assert!((transformed_normal(&m, Vec3::X) - Vec3::NEG_X).length() < 1e-6);
        let twice = Transform {
            scale: Vec3::new(-1.0, -2.0, 1.0),
            ..Transform::default()
        };
        assert!(!DrawMatrices::from_model(twice.matrix()).unwrap().mirrored);
    }

    #[test]
    fn singular_and_nan_transforms_are_refused_tiny_and_huge_scales_are_not() {
        let flat = Transform {
            scale: Vec3::new(1.0, 0.0, 1.0),
            ..Transform::default()
        };
        assert_eq!(
            DrawMatrices::from_model(flat.matrix()),
            Err(SingularTransform::Singular)
        );
        assert_eq!(
            DrawMatrices::from_model(Mat4::from_translation(Vec3::new(f32::NAN, 0.0, 0.0))),
            Err(SingularTransform::NotFinite)
        );
        for s in [1e-7, 1e7] {
            let scaled = Transform {
                scale: Vec3::splat(s),
                ..Transform::default()
            };
            let m = DrawMatrices::from_model(scaled.matrix()).unwrap();
            assert!(m.normal.is_finite());
            assert!((transformed_normal(&m, Vec3::Y) - Vec3::Y).length() < 1e-6);
        }
    }
}
