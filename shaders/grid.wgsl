// The ground grid and axes (`--grid`): lines whose ends the renderer works out relative to the
// eye in f64 each frame, so only the camera's turn and projection are left to the GPU.

// The first member of the Phong pass's globals, which this shader binds as they are.
struct Globals {
    view_proj: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> globals: Globals;

struct LineOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec3<f32>,
}

@vertex
fn vs_line(@location(0) position: vec3<f32>, @location(1) colour: vec3<f32>) -> LineOutput {
    var out: LineOutput;
    out.clip = globals.view_proj * vec4<f32>(position, 1.0);
    out.colour = colour;
    return out;
}

@fragment
fn fs_line(in: LineOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(in.colour, 1.0);
}
