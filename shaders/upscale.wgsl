// The preview's upscale: one triangle covering the output, each pixel the small frame sampled
// with linear filtering at the same place.

@group(0) @binding(0) var small_frame: texture_2d<f32>;
@group(0) @binding(1) var small_sampler: sampler;

struct Cover {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_cover(@builtin(vertex_index) index: u32) -> Cover {
    // (0, 0), (2, 0), (0, 2) in uv: the triangle holds the whole output.
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    var out: Cover;
    out.clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_upscale(in: Cover) -> @location(0) vec4<f32> {
    return textureSample(small_frame, small_sampler, in.uv);
}
