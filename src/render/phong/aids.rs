//! What is drawn over the scene when asked ([`ViewAids`]): a ground grid with the x, y and z
//! directions, and every triangle's edges. Neither has a pipeline or a buffer until it is asked
//! for, and each is drawn inside the main pass, after the scene, against its depth.
//!
//! [`ViewAids`]: crate::ecs::components::ViewAids

use glam::DVec3;

use super::pipelines::Pipelines;
use crate::render::Gpu;
use crate::render::target::{DEPTH_FORMAT, TargetFormat};

const GRID_SHADER: &str = include_str!("../../../shaders/grid.wgsl");

/// About how many lines of the grid there are each side of its centre.
const GRID_HALF_LINES: i64 = 10;

/// The grid's lines, the x, y and z directions' (red, green, blue).
const GRID_COLOUR: [f32; 3] = [0.2, 0.2, 0.2];
const AXIS_COLOURS: [[f32; 3]; 3] = [[0.9, 0.15, 0.15], [0.15, 0.8, 0.15], [0.2, 0.35, 0.95]];

/// One end of a grid line, relative to the eye.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct LineVertex {
    pub position: [f32; 3],
    pub colour: [f32; 3],
}

/// The grid under the scene bounded by `lo..hi` for a camera whose up is `up`, each end
/// relative to `eye` (worked in f64, so the grid stays put however far out the scene is): a
/// square of lines a power of ten apart (the one nearest a tenth of the scene's size), on the
/// plane through the lowest corner across `up`, reaching past the scene by its size on every
/// side, its lines at whole multiples of their spacing; then the x, y and z directions from its
/// centre, half as long as it reaches.
pub(super) fn grid_lines((lo, hi): (DVec3, DVec3), up: DVec3, eye: DVec3) -> Vec<LineVertex> {
    let Some(up) = up.try_normalize() else {
        return Vec::new();
    };
    // The world axis furthest from up, made square to it, and the third.
    let across = [DVec3::X, DVec3::Z, DVec3::Y]
        .into_iter()
        .min_by(|a, b| a.dot(up).abs().total_cmp(&b.dot(up).abs()))
        .expect("three axes");
    let a = (across - up * across.dot(up)).normalize();
    let b = up.cross(a);
    let corners = crate::core::mesh::box_corners(lo, hi);
    let floor = corners
        .iter()
        .map(|c| c.dot(up))
        .fold(f64::INFINITY, f64::min);
    let size = (hi - lo).length();
    if !(size.is_finite() && size > 0.0 && floor.is_finite()) {
        return Vec::new();
    }
    let spacing = 10f64.powf((size / GRID_HALF_LINES as f64).log10().round());
    let centre = (lo + hi) * 0.5;
    let snap = |v: f64| (v / spacing).round() * spacing;
    let origin = a * snap(centre.dot(a)) + b * snap(centre.dot(b)) + up * floor;
    let half_lines = (size / spacing).ceil() as i64;
    let reach = spacing * half_lines as f64;
    let vertex = |at: DVec3, colour| LineVertex {
        position: (at - eye).as_vec3().into(),
        colour,
    };
    let mut lines = Vec::with_capacity(8 * half_lines as usize + 10);
    for k in -half_lines..=half_lines {
        let offset = k as f64 * spacing;
        for (along, across) in [(a, b), (b, a)] {
            let middle = origin + across * offset;
            lines.push(vertex(middle - along * reach, GRID_COLOUR));
            lines.push(vertex(middle + along * reach, GRID_COLOUR));
        }
    }
    for (axis, colour) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().zip(AXIS_COLOURS) {
        lines.push(vertex(origin, colour));
        lines.push(vertex(origin + axis * reach * 0.5, colour));
    }
    lines
}

/// The pipelines and buffer of the aids asked for so far, for one target.
#[derive(Default)]
pub(super) struct Aids {
    target: Option<TargetFormat>,
    edges: Option<Result<wgpu::RenderPipeline, String>>,
    grid: Option<Result<wgpu::RenderPipeline, String>>,
    grid_lines: Option<wgpu::Buffer>,
    grid_vertices: u32,
}

impl Aids {
    /// Builds what `edges` and `grid` need for `target` (again, where the target changed);
    /// the device's refusal, once, where it has no line mode or refuses a pipeline.
    pub fn prepare(
        &mut self,
        gpu: &Gpu,
        pipelines: &Pipelines,
        target: TargetFormat,
        (edges, grid): (bool, bool),
    ) -> Vec<String> {
        if self.target != Some(target) {
            self.edges = None;
            self.grid = None;
            self.target = Some(target);
        }
        let mut refused = Vec::new();
        if edges && self.edges.is_none() {
            let made = if gpu
                .device
                .features()
                .contains(wgpu::Features::POLYGON_MODE_LINE)
            {
                gpu.scoped(|| edges_pipeline(gpu, pipelines, target))
            } else {
                Err("this graphics device cannot draw triangles as lines".into())
            };
            if let Err(e) = &made {
                refused.push(format!("the edges are not drawn: {e}"));
            }
            self.edges = Some(made);
        }
        if grid && self.grid.is_none() {
            let made = gpu.scoped(|| grid_pipeline(gpu, pipelines, target));
            if let Err(e) = &made {
                refused.push(format!("the grid is not drawn: {e}"));
            }
            self.grid = Some(made);
        }
        refused
    }

    /// Writes this frame's grid (see [`grid_lines`]).
    pub fn write_grid(&mut self, gpu: &Gpu, lines: &[LineVertex]) {
        self.grid_vertices = lines.len() as u32;
        gpu.grow_and_write(
            &mut self.grid_lines,
            "grid lines",
            wgpu::BufferUsages::VERTEX,
            bytemuck::cast_slice(lines),
        );
    }

    /// The edges' pipeline, once prepared and built.
    pub fn edges(&self) -> Option<&wgpu::RenderPipeline> {
        self.edges.as_ref()?.as_ref().ok()
    }

    /// Draws the grid written last into `pass`, whose group 0 holds the globals.
    pub fn draw_grid(&self, pass: &mut wgpu::RenderPass<'_>) {
        let (Some(Ok(pipeline)), Some(lines)) = (&self.grid, &self.grid_lines) else {
            return;
        };
        if self.grid_vertices == 0 {
            return;
        }
        pass.set_pipeline(pipeline);
        pass.set_vertex_buffer(0, lines.slice(..));
        pass.draw(0..self.grid_vertices, 0..1);
    }

    /// How many pipelines the aids hold: none until asked for.
    pub fn pipeline_count(&self) -> usize {
        [&self.edges, &self.grid]
            .iter()
            .filter(|p| matches!(p, Some(Ok(_))))
            .count()
    }
}

/// What an aid's lines do with depth: hidden behind the scene, drawn on a surface they lie on
/// (reversed Z: nearer is greater), and leaving the depth as it is.
fn over_the_scene(bias: wgpu::DepthBiasState) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(false),
        depth_compare: Some(wgpu::CompareFunction::GreaterEqual),
        stencil: Default::default(),
        bias,
    }
}

fn colour_target(target: TargetFormat) -> [Option<wgpu::ColorTargetState>; 1] {
    [Some(wgpu::ColorTargetState {
        format: target.color,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })]
}

/// The scene's triangles again, as lines, through the Phong pass's own vertex stage, pulled a
/// little toward the eye so the surface they outline does not hide them.
fn edges_pipeline(gpu: &Gpu, pipelines: &Pipelines, target: TargetFormat) -> wgpu::RenderPipeline {
    let device = &gpu.device;
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("edges"),
        bind_group_layouts: &[
            Some(pipelines.globals_layout()),
            Some(pipelines.material_layout()),
        ],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("edges"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: pipelines.shader(),
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &pipelines.vertex_buffers(),
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            polygon_mode: wgpu::PolygonMode::Line,
            ..Default::default()
        },
        depth_stencil: Some(over_the_scene(wgpu::DepthBiasState {
            constant: 8,
            slope_scale: 1.0,
            clamp: 0.0,
        })),
        multisample: wgpu::MultisampleState {
            count: target.sample_count,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: pipelines.shader(),
            entry_point: Some("fs_edge"),
            compilation_options: Default::default(),
            targets: &colour_target(target),
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn grid_pipeline(gpu: &Gpu, pipelines: &Pipelines, target: TargetFormat) -> wgpu::RenderPipeline {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("grid.wgsl"),
        source: wgpu::ShaderSource::Wgsl(GRID_SHADER.into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("grid"),
        bind_group_layouts: &[Some(pipelines.globals_layout())],
        immediate_size: 0,
    });
    const ATTRIBUTES: [wgpu::VertexAttribute; 2] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("grid"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_line"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<LineVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &ATTRIBUTES,
            })],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::LineList,
            ..Default::default()
        },
        depth_stencil: Some(over_the_scene(Default::default())),
        multisample: wgpu::MultisampleState {
            count: target.sample_count,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_line"),
            compilation_options: Default::default(),
            targets: &colour_target(target),
        }),
        multiview_mask: None,
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_grid_lies_under_the_scene_across_up_its_lines_a_power_of_ten_apart() {
        for (up, bounds) in [
            (
                DVec3::Y,
                (
                    DVec3::new(1e6 - 2.0, 1.0, -3.0),
                    DVec3::new(1e6 + 2.0, 4.0, 3.0),
                ),
            ),
            (
                DVec3::Z,
                (DVec3::new(-0.02, -0.01, 0.5), DVec3::new(0.02, 0.03, 0.6)),
            ),
        ] {
            // Relative to an eye near the scene, as a camera seeing it is.
            let eye = bounds.1 + DVec3::splat(3.0);
            let lines = grid_lines(bounds, up, eye);
            let grid = &lines[..lines.len() - 6];
            assert_eq!(grid.len() % 4, 0);
            let world = |v: &LineVertex| Vec3::from(v.position).as_dvec3() + eye;
            let floor = crate::core::mesh::box_corners(bounds.0, bounds.1)
                .iter()
                .map(|c| c.dot(up))
                .fold(f64::INFINITY, f64::min);
            let size = (bounds.1 - bounds.0).length();
            for end in grid {
                let at = world(end);
                assert!((at.dot(up) - floor).abs() < 1e-6 * size.max(1.0), "{at}");
                assert_eq!(end.colour, GRID_COLOUR);
            }
            // Parallel neighbours one spacing apart, a power of ten near a tenth of the size.
            let spacing = (world(&grid[4]) - world(&grid[0])).length();
            assert!(
                (spacing.log10() - spacing.log10().round()).abs() < 1e-6,
                "{spacing}"
            );
            assert!(
                spacing > size / 40.0 && spacing < size / 2.0,
                "{spacing} for {size}"
            );
            // Wider than the scene on every side.
            let half_lines = (size / spacing).ceil() as i64;
            let reach = spacing * half_lines as f64;
            let centre = (bounds.0 + bounds.1) * 0.5;
            assert!(reach >= (bounds.1 - centre).length() * 0.9);
            let axes = &lines[lines.len() - 6..];
            for (pair, colour) in axes.chunks(2).zip(AXIS_COLOURS) {
                assert_eq!(pair[0].colour, colour);
            }
        }
    }
}
