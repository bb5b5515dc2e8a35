//! Components and resources: plain data, no behaviour beyond small derived values.

use std::sync::Arc;
use std::time::Duration;

use bevy_ecs::prelude::*;
use glam::{DVec3, Mat4, Vec3};
use smallvec::SmallVec;

use crate::core::animation::{self, Animation};
use crate::core::camera::{CameraController, CameraInput, ControllerSettings};
use crate::core::color::ColorMode;
use crate::core::lighting::Shading;
use crate::core::material::{Maps, Material, MaterialSource};
use crate::core::mesh::MeshData;
use crate::core::texture::TextureImage;
use crate::core::transform::{DrawMatrices, SingularTransform, Transform};

/// Which description in the scene file an entity comes from ("cornell box/tallBox", "light 0"):
/// a reload updates the entity with the same key in place.
#[derive(Component, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SceneKey(pub String);

/// The scene object a part was loaded from.
#[derive(Component, Clone, Debug, PartialEq, Eq)]
pub struct PartOf(pub String);

/// The matrices the renderer draws a part with, derived from [`Transform`] when it changes; an
/// error for a transform that cannot be drawn, which the renderer then skips.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct WorldMatrices(pub Result<DrawMatrices, SingularTransform>);

impl WorldMatrices {
    pub fn of(transform: &Transform) -> Self {
        Self(DrawMatrices::of(transform))
    }
}

/// Index into [`Meshes`].
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshId(pub u32);

/// Index into [`Textures`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TextureId(pub u32);

/// A part's look, shared by every part that looks the same: a million cubes in a few presets
/// hold a few looks, not a million (and each entity a pointer, not 88 bytes).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct Surface(pub Arc<Look>);

/// What a [`Surface`] holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Look {
    pub material: Arc<Material>,
    /// The images its terms are multiplied by; none for an untextured part.
    pub maps: Maps<TextureId>,
    pub source: MaterialSource,
}

impl std::ops::Deref for Surface {
    type Target = Look;

    fn deref(&self) -> &Look {
        &self.0
    }
}

/// A light; point and spot lights take their position from the entity's [`Transform`].
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    /// Whether parts between it and a surface shadow its diffuse and specular light.
    pub shadows: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Intensity / (c + l·d + q·d²) when `attenuation` is set.
    Point { attenuation: Option<Vec3> },
    /// Travelling along `direction` (unit length).
    Directional { direction: Vec3 },
    /// A point light shining into the cone about `direction` (unit length): full within the
    /// angle whose cosine is `cos_inner`, fading to nothing at `cos_outer`.
    Spot {
        direction: Vec3,
        cos_inner: f32,
        cos_outer: f32,
        attenuation: Option<Vec3>,
    },
}

/// A light that shines the way the camera looks (`scene::HeadlightDesc`), with the colours it
/// has when on. [`crate::ecs::systems::aim_headlights`] aims its `Light` and dims it while
/// [`HeadlightsOn`] says off.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Headlight {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
}

impl Headlight {
    /// Its light, shining along `direction`, lit or not.
    pub fn light(&self, direction: Vec3, on: bool) -> Light {
        let lit = |colour: Vec3| if on { colour } else { Vec3::ZERO };
        Light {
            kind: LightKind::Directional { direction },
            ambient: lit(self.ambient),
            diffuse: lit(self.diffuse),
            specular: lit(self.specular),
            shadows: false,
        }
    }
}

/// Whether headlights shine: what the viewer's L key turns. Without it they do.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeadlightsOn(pub bool);

/// The small cube that shows where a point or spot light is.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightMarker {
    pub light: Entity,
}

/// A perspective camera looking from `eye` at `target`.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    pub target: DVec3,
    pub up: Vec3,
    pub fov_y_degrees: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    /// The view's rotation alone, for positions already relative to the eye: the eye sits at
    /// the origin, looking toward the target. The direction is taken in f64, so it is as good a
    /// billion units from the origin as at it.
    pub fn view_rotation(&self) -> Mat4 {
        let forward = (self.target - self.eye).as_vec3();
        glam::camera::rh::view::look_at_mat4(Vec3::ZERO, forward, self.up)
    }

    /// wgpu's clip space has depth 0..1 (the DirectX convention). Depth is reversed, near at 1
    /// and far at 0, by passing the planes swapped: with a float depth buffer that spreads its
    /// precision evenly in log distance, so near 1e-6 with far 1e9 still sorts surfaces.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(
            self.fov_y_degrees.to_radians(),
            aspect,
            self.far,
            self.near,
        )
    }

    /// How far from the eye the near plane's corners lie, in an image `aspect` wide: nearer
    /// than that, a surface may be cut away.
    pub fn near_corner_distance(&self, aspect: f32) -> f64 {
        let tan_y = (f64::from(self.fov_y_degrees).to_radians() / 2.0).tan();
        let tan_x = tan_y * f64::from(aspect);
        f64::from(self.near) * (1.0 + tan_x * tan_x + tan_y * tan_y).sqrt()
    }
}

/// The camera as the scene file describes it; the live [`Camera`] may have been moved by the
/// user since.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct SceneCamera(pub Camera);

/// The camera's animations: of its eye and of the point it looks at, each applied in order to
/// a pose standing where [`SceneCamera`] puts it.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct AnimatedCamera {
    pub eye: Vec<Animation>,
    pub target: Vec<Animation>,
}

impl AnimatedCamera {
    /// Where `scene` looks from and at `seconds` into the scene; `None` where the animations
    /// bring eye and target together, or line the view up with `up`, so no view exists.
    pub fn pose(&self, scene: &Camera, seconds: f64) -> Option<Camera> {
        let moved = |animations: &[Animation], at: glam::DVec3| {
            let start = Transform::from_translation(at);
            animation::apply_exact(animations, &start, seconds).translation
        };
        let eye = moved(&self.eye, scene.eye);
        let target = moved(&self.target, scene.target);
        let forward = target - eye;
        let has_view =
            forward.is_finite() && forward.cross(scene.up.as_dvec3()).length_squared() > 0.0;
        has_view.then_some(Camera {
            eye,
            target,
            ..*scene
        })
    }
}

/// Animations of an entity, applied in order to `base` at the scene time.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct Animated {
    pub base: Transform,
    /// One curve is kept in the component itself, where the animation system's pass over
    /// every entity finds it: a list on the heap of its own, one per entity, made each pose
    /// begin with a cache miss (with 100,000 spinning cubes, the frame's CPU time went from
    /// 24–27 ms to 18–19 ms when the curve moved in).
    pub animations: SmallVec<[Animation; 1]>,
}

/// The scene time in seconds. Kept in f64 so that a long run does not lose precision: each
/// animation wraps it by its own period before anything becomes f32.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct SceneClock {
    pub seconds: f64,
}

/// What the user did since the last frame and where the frame is in time: written by the
/// viewer before each run of the frame schedule.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameInput {
    pub camera: CameraInput,
    /// How long the last frame took, which the camera glides over.
    pub dt: f64,
    /// Monotonic time since the viewer's first frame. Integer nanoseconds, so the scene time
    /// worked from it stays exact however long the viewer runs, where a sum of frame times
    /// would drift.
    pub elapsed: Duration,
    /// The scene time a scripted run (`--frames`) shows this frame, worked from the frame's
    /// number alone so that it is reproducible; it overrides `elapsed`, pause and speed.
    pub scripted_time: Option<f64>,
    pub viewport: (u32, u32),
}

/// Whether scene time runs, and how fast. Scene time is a closed form of elapsed time from an
/// anchor, the moment of the last pause, resume or speed change, so a year of frames adds no
/// rounding: scene = anchor scene time + (elapsed − anchor elapsed) · speed while playing.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct Playback {
    paused: bool,
    speed: f64,
    anchor_elapsed: Duration,
    anchor_scene_seconds: f64,
    /// The scene time playback starts from, and starts from again on [`Playback::restart`].
    start_seconds: f64,
}

impl Default for Playback {
    /// Playing at normal speed from scene time 0 at elapsed 0.
    fn default() -> Self {
        Self {
            paused: false,
            speed: 1.0,
            anchor_elapsed: Duration::ZERO,
            anchor_scene_seconds: 0.0,
            start_seconds: 0.0,
        }
    }
}

impl Playback {
    /// Playing at normal speed from `seconds` of scene time at elapsed 0.
    pub fn starting_at(seconds: f64) -> Self {
        Self {
            anchor_scene_seconds: seconds,
            start_seconds: seconds,
            ..Self::default()
        }
    }

    /// Scene time is the start time at `now`, and runs on from there (or stays, if paused).
    pub fn restart(&mut self, now: Duration) {
        self.anchor_elapsed = now;
        self.anchor_scene_seconds = self.start_seconds;
    }

    pub fn is_paused(&self) -> bool {
        self.paused
    }

    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The scene time at `elapsed`. An elapsed time before the anchor, which a monotonic clock
    /// never gives, shows the anchor rather than running time backwards.
    pub fn scene_seconds(&self, elapsed: Duration) -> f64 {
        if self.paused {
            return self.anchor_scene_seconds;
        }
        let since_anchor = elapsed.saturating_sub(self.anchor_elapsed);
        self.anchor_scene_seconds + since_anchor.as_secs_f64() * self.speed
    }

    /// Stops scene time at what it is at `now`.
    pub fn pause(&mut self, now: Duration) {
        self.anchor_at(now);
        self.paused = true;
    }

    /// Runs scene time on from where it stopped: the pause takes no scene time.
    pub fn resume(&mut self, now: Duration) {
        self.anchor_at(now);
        self.paused = false;
    }

    pub fn toggle_pause(&mut self, now: Duration) {
        if self.paused {
            self.resume(now);
        } else {
            self.pause(now);
        }
    }

    /// Multiplies the speed from `now` on; the scene time at `now` stays what it was. A speed
    /// that would round to 0 or overflow is refused: time could never run again, or would be
    /// infinite.
    pub fn scale_speed(&mut self, now: Duration, factor: f64) {
        let speed = self.speed * factor;
        if speed.is_normal() {
            self.anchor_at(now);
            self.speed = speed;
        }
    }

    fn anchor_at(&mut self, now: Duration) {
        self.anchor_scene_seconds = self.scene_seconds(now);
        self.anchor_elapsed = now;
    }
}

/// The interactive camera, which the camera system turns input into views with.
#[derive(Resource)]
pub struct CameraRig(pub CameraController);

impl CameraRig {
    /// A rig starting from the scene's camera, its zoom range set by the scene's own scale
    /// (1e-4 to 1e4 times the camera's distance), so a scene 1e-7 across zooms like one 1 across.
    pub fn from_camera(camera: &Camera) -> Self {
        let distance = (camera.eye - camera.target).length();
        let settings = ControllerSettings {
            min_distance: distance * 1e-4,
            max_distance: distance * 1e4,
            ..Default::default()
        };
        Self(CameraController::with_settings(
            camera.eye,
            camera.target,
            camera.up,
            settings,
        ))
    }
}

/// Every mesh of the scene, shared by the parts that use it; the renderer uploads each once.
#[derive(Resource, Clone, Debug, Default)]
pub struct Meshes(pub Vec<Arc<MeshData>>);

/// Every image the scene's maps use; empty for an untextured scene.
#[derive(Resource, Clone, Debug, Default)]
pub struct Textures(pub Vec<Arc<TextureImage>>);

/// What is drawn over the scene to help read it, when asked (`--grid`, `--edges`, the viewer's
/// G and M keys): a ground grid with the axes, and every triangle's edges. Without it, neither.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ViewAids {
    pub grid: bool,
    pub edges: bool,
}

/// Scene-wide look.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct SceneLook {
    pub background: Vec3,
    pub color: ColorMode,
    pub shading: Shading,
}

/// What a World shows before any scene has loaded (one broken at launch).
impl Default for SceneLook {
    fn default() -> Self {
        Self {
            background: crate::scene::DEFAULT_BACKGROUND.into(),
            color: ColorMode::default(),
            shading: Shading::default(),
        }
    }
}
