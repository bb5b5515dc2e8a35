//! The pass's pipelines and the bind group layouts they share (as `bindings` describes them),
//! built on first use and shared by every renderer on the device: an untextured scene never
//! builds the textured pipeline, nor the texture bind group layout, and an opaque one no
//! blending or cut-out pipeline.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, PoisonError};

use super::bindings::{
    color_layout, instance_layout, shadow_layouts, tangent_layout, texture_layout,
    untextured_vertex_layout, vertex_layout,
};
use crate::core::lighting::{MAX_LIGHTS, Shading};
use crate::ecs::components::{Light, LightKind};
use crate::render::Gpu;
use crate::render::target::{DEPTH_FORMAT, TargetFormat};

const SHADER: &str = include_str!("../../../shaders/phong.wgsl");
const SHADOWS: &str = include_str!("../../../shaders/shadows.wgsl");

/// The shader as the device gets it: the WGSL file after the constants only Rust defines.
pub(crate) fn shader_source() -> String {
    format!("const MAX_LIGHTS: u32 = {MAX_LIGHTS}u;\n{SHADER}")
}

/// The shader of a scene with shadows: `shadows.wgsl` in place of the placeholder
/// `shadow_factor`. A separate module, because WGSL counts every binding an entry point can
/// reach as used, and a scene without shadows must bind no shadow maps.
pub(crate) fn shadowed_shader_source() -> String {
    let start = SHADER
        .find("// BEGIN shadow_factor")
        .expect("phong.wgsl marks its shadow_factor");
    let end_marker = "// END shadow_factor";
    let end = SHADER.find(end_marker).expect("phong.wgsl marks its end") + end_marker.len();
    format!(
        "const MAX_LIGHTS: u32 = {MAX_LIGHTS}u;\nconst MAX_SHADOW_LAYERS: u32 = {}u;\n{}{SHADOWS}{}",
        super::shadows::MAX_SHADOW_LAYERS,
        &SHADER[..start],
        &SHADER[end..]
    )
}

/// Draws triangles with the plain pipeline, the textured one, the one for meshes with vertex
/// colours (which binds the maps too, blank where a part has none, and the arena's colour
/// buffer), or the normal-mapped one (the maps and the tangent buffer, and the colours where
/// the mesh has them); or a mesh's segments or points, unlit, with the colour buffer where the
/// mesh has colours. The segment, point and normal-mapped pipelines are built only for a scene
/// that has them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum Variant {
    Untextured,
    Textured,
    Colored,
    NormalMapped { colored: bool },
    Lines { colored: bool },
    Points { colored: bool },
}

impl Variant {
    pub fn binds_maps(self) -> bool {
        matches!(
            self,
            Variant::Textured | Variant::Colored | Variant::NormalMapped { .. }
        )
    }

    /// Whether it draws a mesh's triangles, lit.
    pub fn draws_triangles(self) -> bool {
        matches!(
            self,
            Variant::Untextured
                | Variant::Textured
                | Variant::Colored
                | Variant::NormalMapped { .. }
        )
    }

    fn reads_colors(self) -> bool {
        matches!(
            self,
            Variant::Colored
                | Variant::NormalMapped { colored: true }
                | Variant::Lines { colored: true }
                | Variant::Points { colored: true }
        )
    }
}

/// Which faces a draw shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum Sides {
    /// Both, a back face lit as seen from behind: what any mesh may need.
    Both,
    /// Only those wound counter-clockwise on screen: a solid mesh seen from outside, whose
    /// back faces all lie behind its front ones. The device skips the back faces before it
    /// rasterizes them (a million cubes: a quarter less memory, a fifth less time).
    Front,
    /// Only those wound clockwise on screen: a blended part's far side, drawn before its near
    /// side (`Front`), so a convex part blends its layers in the order they lie.
    Back,
}

/// How a draw's fragments cover what lies behind them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) struct Coverage {
    /// Blended over what is behind by the material's opacity, writing no depth: drawn after
    /// every opaque part, back to front. First, so such batches sort last.
    pub blended: bool,
    /// Left out where the alpha map is below one half (`CUT_OUT` in the shader).
    pub cut_out: bool,
}

/// Where the Phong terms are evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Lighting {
    /// Per fragment, as the original program's shader: the default.
    #[default]
    PerFragment,
    /// Per vertex (Gouraud), interpolated across triangles: cheaper, and blurs highlights.
    PerVertex,
}

/// What a pipeline of the pass is built for: each field a way its shader is specialised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    variant: Variant,
    sides: Sides,
    coverage: Coverage,
    lighting: Lighting,
    target: TargetFormat,
    shadowed: bool,
    lights: LightFeatures,
}

/// What the scene's lights and shading ask of the shader, each a pipeline-overridable constant
/// (`LIGHT_COUNT`, `SPOTS`, `FALLOFF`, `BLINN`), so the device compiles a loop of known count and
/// a scene pays only for the light terms it has.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(super) struct LightFeatures {
    pub count: u32,
    /// Some light is a spot: cones are worked out.
    pub spots: bool,
    /// Some light falls off with distance.
    pub falloff: bool,
    /// Blinn-Phong's specular term rather than Phong's.
    pub blinn: bool,
}

impl LightFeatures {
    pub fn of<'a>(lights: impl Iterator<Item = &'a Light>, shading: Shading) -> Self {
        let mut features = Self {
            blinn: shading == Shading::BlinnPhong,
            ..Self::default()
        };
        for light in lights.take(MAX_LIGHTS) {
            features.count += 1;
            let (spot, attenuation) = match light.kind {
                LightKind::Point { attenuation } => (false, attenuation),
                LightKind::Directional { .. } => (false, None),
                LightKind::Spot { attenuation, .. } => (true, attenuation),
            };
            features.spots |= spot;
            features.falloff |= attenuation.is_some();
        }
        features
    }

    pub fn constants(&self) -> [(&'static str, f64); 4] {
        let flag = |on: bool| f64::from(u8::from(on));
        [
            ("LIGHT_COUNT", f64::from(self.count)),
            ("SPOTS", flag(self.spots)),
            ("FALLOFF", flag(self.falloff)),
            ("BLINN", flag(self.blinn)),
        ]
    }
}

/// What every Phong pass on one device draws with: the shaders, the bind group layouts and each
/// pipeline built so far. Made once per device ([`Gpu::shared`]), so a second renderer, the
/// report's next case or a viewer's new window builds nothing a first one built.
pub(super) struct PipelineLibrary {
    shader: wgpu::ShaderModule,
    /// Group 0: the camera and lights.
    globals_layout: wgpu::BindGroupLayout,
    /// Group 1: every material the entities use, in a storage buffer.
    material_layout: wgpu::BindGroupLayout,
    /// Group 2: the maps (diffuse, specular, emission) and their sampler; made with the first
    /// textured pipeline or upload on the device.
    texture_layout: OnceLock<wgpu::BindGroupLayout>,
    /// Made with the first scene with shadows on the device whose shadow pipeline it builds.
    shadows: OnceLock<Arc<ShadowPipelines>>,
    /// Only what the device built: one it refused (out of memory, say) is tried again by the
    /// next renderer, while each renderer keeps its own refusal (see [`Pipelines`]).
    built: Mutex<HashMap<PipelineKey, wgpu::RenderPipeline>>,
}

/// What a scene with shadows draws with besides: its shader, the layouts of group 3 (the maps for
/// the main pass, the matrices and the layer index for the shadow pass) and the depth-only
/// pipeline.
pub(super) struct ShadowPipelines {
    shader: wgpu::ShaderModule,
    pub main_layout: wgpu::BindGroupLayout,
    pub pass_layout: wgpu::BindGroupLayout,
    pub depth: Result<DepthPipelines, String>,
}

/// The shadow pass's pipelines, apart by the depth bias their layers' projection asks for.
pub(super) struct DepthPipelines {
    pub perspective: wgpu::RenderPipeline,
    pub cascades: wgpu::RenderPipeline,
}

/// A depth-only pipeline of the shadow pass, its depth biased by `(constant, slope_scale)`.
fn depth_pipeline(
    device: &wgpu::Device,
    (layout, shader): (&wgpu::PipelineLayout, &wgpu::ShaderModule),
    label: &str,
    (constant, slope_scale): (i32, f32),
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_shadow"),
            compilation_options: Default::default(),
            buffers: &[Some(vertex_layout()), Some(instance_layout())],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: super::shadows::SHADOW_DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: wgpu::DepthBiasState {
                constant,
                slope_scale,
                clamp: 0.0,
            },
        }),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

impl PipelineLibrary {
    /// The library of `gpu`'s device, made on first use; the device's error if it refuses the
    /// shader or layouts (a later call tries again).
    fn of(gpu: &Gpu) -> Result<Arc<Self>, String> {
        gpu.shared(|| gpu.scoped(|| Self::new(&gpu.device)))
    }

    fn new(device: &wgpu::Device) -> Self {
        let buffer_entry = |ty| wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        Self {
            shader: device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("phong.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader_source().into()),
            }),
            globals_layout: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("globals"),
                entries: &[buffer_entry(wgpu::BufferBindingType::Uniform)],
            }),
            material_layout: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("materials"),
                entries: &[buffer_entry(wgpu::BufferBindingType::Storage {
                    read_only: true,
                })],
            }),
            texture_layout: OnceLock::new(),
            shadows: OnceLock::new(),
            built: Mutex::new(HashMap::new()),
        }
    }

    fn texture_layout(&self, device: &wgpu::Device) -> &wgpu::BindGroupLayout {
        self.texture_layout.get_or_init(|| texture_layout(device))
    }

    /// How many pipelines were built on the device, by every renderer on it.
    fn count(&self) -> usize {
        self.lock().len()
    }

    fn lock(&self) -> MutexGuard<'_, HashMap<PipelineKey, wgpu::RenderPipeline>> {
        // A thread that panicked while building left at worst a key missing: built again.
        self.built.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The pipeline for `key`, built if no renderer on the device built it yet.
    fn pipeline(&self, gpu: &Gpu, key: PipelineKey) -> Result<wgpu::RenderPipeline, String> {
        let mut built = self.lock();
        if let Some(pipeline) = built.get(&key) {
            return Ok(pipeline.clone());
        }
        let made = gpu.scoped(|| self.build(gpu, key))?;
        built.insert(key, made.clone());
        Ok(made)
    }

    /// The shadow pipelines, kept once the device has built their depth pipeline.
    fn shadows(&self, gpu: &Gpu) -> Arc<ShadowPipelines> {
        if let Some(shadows) = self.shadows.get() {
            return shadows.clone();
        }
        let made = Arc::new(self.build_shadows(gpu));
        if made.depth.is_ok() {
            // Another thread may have kept one first: that one serves every renderer.
            return self.shadows.get_or_init(|| made).clone();
        }
        made
    }

    fn build_shadows(&self, gpu: &Gpu) -> ShadowPipelines {
        let device = &gpu.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("phong.wgsl with shadows.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shadowed_shader_source().into()),
        });
        let [main_layout, pass_layout] = shadow_layouts(device);
        let depth = gpu.scoped(|| {
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow pass"),
                bind_group_layouts: &[
                    Some(&self.globals_layout),
                    Some(&self.material_layout),
                    None,
                    Some(&pass_layout),
                ],
                immediate_size: 0,
            });
            // Slope-scaled: a surface lit at a grazing angle needs more room before it shadows
            // itself. Each chosen by measurement against shadow rays (README, "Shadows").
            let pipeline = |label, constant, slope_scale| {
                depth_pipeline(device, (&layout, &shader), label, (constant, slope_scale))
            };
            DepthPipelines {
                // A point light's cube and a spot's view: at 2 and 2 the cube beside its
                // caster shows acne (33 dB against 45).
                perspective: pipeline("shadow pass", 4, 3.0),
                // 2 and 2 put 99.9 % of the conference room's shadow edges within 2 pixels
                // where 4 and 3, which leak light under ledges, put 98.6 %; an offset along the
                // normal did worse with either.
                cascades: pipeline("shadow pass, cascades", 2, 2.0),
            }
        });
        ShadowPipelines {
            shader,
            main_layout,
            pass_layout,
            depth,
        }
    }

    fn build(&self, gpu: &Gpu, key: PipelineKey) -> wgpu::RenderPipeline {
        let device = &gpu.device;
        let texture_layout = key
            .variant
            .binds_maps()
            .then(|| self.texture_layout(device));
        // Segments and points are unlit: they read no shadow maps.
        let shadows = (key.shadowed && key.variant.draws_triangles()).then(|| self.shadows(gpu));
        let shadow_layout = shadows.as_ref().map(|s| &s.main_layout);
        let layouts = [
            Some(&self.globals_layout),
            Some(&self.material_layout),
            texture_layout,
            shadow_layout,
        ];
        let used = if shadow_layout.is_some() {
            4
        } else if texture_layout.is_some() {
            3
        } else {
            2
        };
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("phong"),
            bind_group_layouts: &layouts[..used],
            immediate_size: 0,
        });
        let module = shadows.as_ref().map_or(&self.shader, |s| &s.shader);
        let (vertex_entry, fragment_entry, vertices) = entry_points(key.lighting, key.variant);
        let colors = key.variant.reads_colors().then(color_layout);
        // Lit per vertex, a normal map has no fragment to turn the normal of: its parts are
        // drawn as textured ones.
        let tangents = (matches!(key.variant, Variant::NormalMapped { .. })
            && key.lighting == Lighting::PerFragment)
            .then(tangent_layout);
        let mut constants = key.lights.constants().to_vec();
        constants.push(("CUT_OUT", f64::from(u8::from(key.coverage.cut_out))));
        let specialised = wgpu::PipelineCompilationOptions {
            constants: &constants,
            ..Default::default()
        };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(fragment_entry),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some(vertex_entry),
                compilation_options: specialised.clone(),
                buffers: &[Some(vertices), Some(instance_layout()), colors, tangents],
            },
            // Two-sided, the shader turns back faces' normals around; or front faces only.
            primitive: wgpu::PrimitiveState {
                topology: match key.variant {
                    Variant::Lines { .. } => wgpu::PrimitiveTopology::LineList,
                    _ => wgpu::PrimitiveTopology::TriangleList,
                },
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: match key.sides {
                    Sides::Both => None,
                    Sides::Front => Some(wgpu::Face::Back),
                    Sides::Back => Some(wgpu::Face::Front),
                },
                ..Default::default()
            },
            // What is blended hides nothing behind it: what comes after is blended over it.
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(!key.coverage.blended),
                // Reversed Z (near at depth 1, far at 0): see `Camera::projection`.
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: key.target.sample_count,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some(fragment_entry),
                compilation_options: specialised,
                targets: &[Some(wgpu::ColorTargetState {
                    format: key.target.color,
                    blend: key
                        .coverage
                        .blended
                        .then_some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}

/// The vertex and fragment entry points `variant` draws with in `lighting`, and the vertex
/// buffer as they read it.
fn entry_points(
    lighting: Lighting,
    variant: Variant,
) -> (
    &'static str,
    &'static str,
    wgpu::VertexBufferLayout<'static>,
) {
    // An untextured part's vertices are read without their texture coordinates.
    match (lighting, variant) {
        (Lighting::PerFragment, Variant::Untextured) => {
            ("vs_main", "fs_untextured", untextured_vertex_layout())
        }
        (Lighting::PerFragment, Variant::Textured) => {
            ("vs_textured", "fs_textured", vertex_layout())
        }
        (Lighting::PerVertex, Variant::Untextured) => {
            ("vs_gouraud", "fs_gouraud_untextured", vertex_layout())
        }
        (Lighting::PerVertex, Variant::Textured) => {
            ("vs_gouraud", "fs_gouraud_textured", vertex_layout())
        }
        (Lighting::PerFragment, Variant::Colored) => ("vs_colored", "fs_colored", vertex_layout()),
        (Lighting::PerVertex, Variant::Colored | Variant::NormalMapped { colored: true }) => {
            ("vs_gouraud_colored", "fs_gouraud_textured", vertex_layout())
        }
        (Lighting::PerVertex, Variant::NormalMapped { colored: false }) => {
            ("vs_gouraud", "fs_gouraud_textured", vertex_layout())
        }
        (Lighting::PerFragment, Variant::NormalMapped { colored }) => (
            if colored {
                "vs_normal_mapped_colored"
            } else {
                "vs_normal_mapped"
            },
            "fs_normal_mapped",
            vertex_layout(),
        ),
        (_, Variant::Lines { colored }) => (
            if colored {
                "vs_line_colored"
            } else {
                "vs_line"
            },
            "fs_unlit",
            untextured_vertex_layout(),
        ),
        // A point's corner comes in the texture coordinate (see `arena`).
        (_, Variant::Points { colored }) => (
            if colored {
                "vs_point_colored"
            } else {
                "vs_point"
            },
            "fs_unlit",
            vertex_layout(),
        ),
    }
}

/// One renderer's choice of pipelines (its target, lighting and whether it shadows) and those
/// it took from the device's [`PipelineLibrary`], kept so a frame finds them without a lock.
pub(super) struct Pipelines {
    library: Arc<PipelineLibrary>,
    target: TargetFormat,
    lighting: Lighting,
    /// What the scene's lights ask for, which the pipelines are specialised to.
    lights: LightFeatures,
    /// Taken with this renderer's first textured pipeline or upload: an untextured scene never
    /// holds one.
    texture_layout: Option<wgpu::BindGroupLayout>,
    /// Every pipeline this renderer took, so switching lighting or target and back builds
    /// nothing; one the device refused keeps its error, so it is reported once, not every
    /// frame.
    taken: HashMap<PipelineKey, Result<wgpu::RenderPipeline, String>>,
    /// Only while a light casts shadows.
    shadows: Option<Arc<ShadowPipelines>>,
}

impl Pipelines {
    /// The pipelines of `gpu`'s device, for drawing into `target`; the device's error if it
    /// cannot make the shader or layouts.
    pub fn new(gpu: &Gpu, target: TargetFormat) -> Result<Self, String> {
        Ok(Self {
            library: PipelineLibrary::of(gpu)?,
            target,
            lighting: Lighting::default(),
            lights: LightFeatures::default(),
            texture_layout: None,
            taken: HashMap::new(),
            shadows: None,
        })
    }

    pub fn globals_layout(&self) -> &wgpu::BindGroupLayout {
        &self.library.globals_layout
    }

    pub fn material_layout(&self) -> &wgpu::BindGroupLayout {
        &self.library.material_layout
    }

    /// The shader without shadows, for what draws through its vertex stage besides the pass.
    pub fn shader(&self) -> &wgpu::ShaderModule {
        &self.library.shader
    }

    /// The vertex and instance buffers' layouts, as an untextured draw of the pass binds them.
    pub fn vertex_buffers(&self) -> [Option<wgpu::VertexBufferLayout<'static>>; 2] {
        [Some(untextured_vertex_layout()), Some(instance_layout())]
    }

    /// Whether the pipelines draw shadows; switching on takes the shadow pass's pipeline too
    /// (its error, if the device refused it), switching off lets go of the shadowed pipelines.
    pub fn set_shadowed(&mut self, gpu: &Gpu, shadowed: bool) -> Option<String> {
        if shadowed == self.shadows.is_some() {
            return None;
        }
        self.taken.retain(|key, _| !key.shadowed);
        if !shadowed {
            self.shadows = None;
            return None;
        }
        let shadows = self.library.shadows(gpu);
        let error = shadows
            .depth
            .as_ref()
            .err()
            .map(|e| format!("the shadow pipeline: {e}"));
        self.shadows = Some(shadows);
        error
    }

    pub fn shadows(&self) -> Option<&ShadowPipelines> {
        self.shadows.as_deref()
    }

    /// Chooses where lighting is evaluated.
    pub fn set_lighting(&mut self, lighting: Lighting) {
        self.lighting = lighting;
    }

    /// Chooses what the pipelines' light loop is specialised to: the scene's lights.
    pub fn set_light_features(&mut self, lights: LightFeatures) {
        self.lights = lights;
    }

    /// Chooses what the pipelines draw into.
    pub fn set_target(&mut self, target: TargetFormat) {
        self.target = target;
    }

    pub fn target(&self) -> TargetFormat {
        self.target
    }

    /// How many pipelines this renderer took (or was refused) so far.
    pub fn count(&self) -> usize {
        self.taken.len()
    }

    /// How many pipelines every renderer on the device built so far.
    pub fn count_on_device(&self) -> usize {
        self.library.count()
    }

    fn key(&self, variant: Variant, sides: Sides, coverage: Coverage) -> PipelineKey {
        PipelineKey {
            variant,
            sides,
            coverage,
            lighting: self.lighting,
            target: self.target,
            shadowed: self.shadows.is_some(),
            lights: self.lights,
        }
    }

    pub fn has_texture_layout(&self) -> bool {
        self.texture_layout.is_some()
    }

    pub fn texture_layout(&mut self, device: &wgpu::Device) -> &wgpu::BindGroupLayout {
        self.texture_layout
            .get_or_insert_with(|| self.library.texture_layout(device).clone())
    }

    /// Takes the pipeline for `variant` drawing `sides` with `coverage` unless this renderer
    /// tried it, building it if no renderer on the device did; returns the device's error if
    /// it is refused.
    pub fn prepare(
        &mut self,
        gpu: &Gpu,
        variant: Variant,
        sides: Sides,
        coverage: Coverage,
    ) -> Option<String> {
        let key = self.key(variant, sides, coverage);
        if self.taken.contains_key(&key) {
            return None;
        }
        if variant.binds_maps() {
            self.texture_layout(&gpu.device);
        }
        let pipeline = self.library.pipeline(gpu, key);
        let error = pipeline.as_ref().err().cloned();
        self.taken.insert(key, pipeline);
        error.map(|e| format!("the {variant:?} pipeline ({sides:?} faces, {coverage:?}): {e}"))
    }

    /// A pipeline [`Self::prepare`] has taken, `None` where the device refused it.
    pub fn get(
        &self,
        variant: Variant,
        sides: Sides,
        coverage: Coverage,
    ) -> Option<&wgpu::RenderPipeline> {
        let key = self.key(variant, sides, coverage);
        self.taken.get(&key)?.as_ref().ok()
    }
}
