// Shadow maps, in the pipelines of a scene where some light casts shadows (the renderer puts
// this file in place of phong.wgsl's placeholder `shadow_factor`). Each directional and spot
// light has one depth layer, each point light (and spot light wider than 60°) six, a cube:
// +x, -x, +y, -y, +z, -z; and each
// layer the light's view and projection of positions relative to the eye. A layer's depth is
// the nearest part's; a point is lit where it is no farther, within the depth bias the shadow
// pass adds, and the edge is softened by 3x3 percentage-closer filtering.

struct ShadowLayers {
    view_proj: array<mat4x4<f32>, MAX_SHADOW_LAYERS>,
}

@group(3) @binding(0) var shadow_maps: texture_depth_2d_array;
@group(3) @binding(1) var shadow_sampler: sampler_comparison;
@group(3) @binding(2) var<uniform> shadow_layers: ShadowLayers;

// x: the layer a shadow pass draws, bound at that layer's dynamic offset.
struct ShadowPass {
    layer: vec4<u32>,
}

@group(3) @binding(3) var<uniform> shadow_pass: ShadowPass;

fn shadow_factor(light: Light, position: vec3<f32>, to_light: vec3<f32>) -> f32 {
    if (light.shadow.x < 0.0) {
        return 1.0;
    }
    var layer = u32(light.shadow.x);
    if (light.shadow.y == 1.0) {
        // The cube face the point is seen through from the light: its largest axis.
        let d = -to_light;
        let a = abs(d);
        if (a.x >= a.y && a.x >= a.z) {
            layer += select(1u, 0u, d.x > 0.0);
        } else if (a.y >= a.z) {
            layer += select(3u, 2u, d.y > 0.0);
        } else {
            layer += select(5u, 4u, d.z > 0.0);
        }
    }
    let clip = shadow_layers.view_proj[layer] * vec4<f32>(position, 1.0);
    if (clip.w <= 0.0) {
        return 1.0;
    }
    let ndc = clip.xyz / clip.w;
    let uv = ndc.xy * vec2<f32>(0.5, -0.5) + vec2<f32>(0.5);
    // Outside what the map covers nothing is known to be in the way.
    if (any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || ndc.z > 1.0) {
        return 1.0;
    }
    let texel = 1.0 / f32(textureDimensions(shadow_maps).x);
    var lit = 0.0;
    for (var y = -1; y <= 1; y = y + 1) {
        for (var x = -1; x <= 1; x = x + 1) {
            let at = uv + vec2<f32>(f32(x), f32(y)) * texel;
            lit += textureSampleCompareLevel(shadow_maps, shadow_sampler, at, layer, ndc.z);
        }
    }
    return lit / 9.0;
}

// The shadow pass: parts' depth as one light's layer sees them.
@vertex
fn vs_shadow(in: VertexInput, entity: Entity) -> @builtin(position) vec4<f32> {
    return shadow_layers.view_proj[shadow_pass.layer.x] * vec4<f32>(from_eye(entity, in.position), 1.0);
}
