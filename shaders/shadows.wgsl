// Shadow maps, in the pipelines of a scene where some light casts shadows (the renderer puts
// this file in place of phong.wgsl's placeholder `shadow_factor`). Each spot light has one
// depth layer, each point light (and spot light wider than 60°) six, a cube: +x, -x, +y, -y,
// +z, -z, and each directional light a few cascades, each fitted to a slice of the view, the
// nearest first; and each layer the light's view and projection of positions relative to the
// eye. A layer's depth is the nearest part's; a point is lit where it is no farther, within
// the depth bias the shadow pass adds, and the edge is softened by percentage-closer
// filtering to 1.5 texels. A point light's cube faces are a little wider than 90°, so the
// filter at a face's border reads what the face drew, not its edge texels again.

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
    let first = u32(light.shadow.x);
    if (light.shadow.y == 2.0) {
        // The finest cascade that holds the point with the filter's reach around it; nearer
        // the eye, its cascade holds it, and past the scene none does, where nothing is in
        // the way. Found first, then read in one place whichever cascade it is (on lavapipe
        // no faster than reading inside the loop: 3.81 against 3.95 shadowed/unshadowed).
        let reach = 2.0 / f32(textureDimensions(shadow_maps).x);
        var cascade = -1;
        var at = vec3<f32>(0.0);
        for (var k = 0; k < i32(light.shadow.z); k = k + 1) {
            at = layer_point(first + u32(k), position);
            if (all(at.xy >= vec2<f32>(reach)) && all(at.xy <= vec2<f32>(1.0 - reach))
                && at.z >= 0.0 && at.z <= 1.0) {
                cascade = k;
                break;
            }
        }
        if (cascade < 0) {
            return 1.0;
        }
        return filtered(first + u32(cascade), at);
    }
    var layer = first;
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
    let at = layer_point(layer, position);
    // Outside what the map covers nothing is known to be in the way.
    if (any(at.xy < vec2<f32>(0.0)) || any(at.xy > vec2<f32>(1.0)) || at.z > 1.0) {
        return 1.0;
    }
    return filtered(layer, at);
}

// Where `position` falls in `layer`: its texture coordinates and depth there; behind the
// light (a depth past 1), where the layer holds nothing, for a point behind a spot.
fn layer_point(layer: u32, position: vec3<f32>) -> vec3<f32> {
    let clip = shadow_layers.view_proj[layer] * vec4<f32>(position, 1.0);
    if (clip.w <= 0.0) {
        return vec3<f32>(0.5, 0.5, 2.0);
    }
    let ndc = clip.xyz / clip.w;
    return vec3<f32>(ndc.xy * vec2<f32>(0.5, -0.5) + vec2<f32>(0.5), ndc.z);
}

// The share of the map around `at` in `layer` no nearer the light than `at`: four taps a
// quarter texel out along each diagonal, each the comparison sampler's blend of the four
// texels around it, so the edge between lit and shadowed is 1.5 texels wide (README,
// "Shadows": chosen over 3x3 taps a texel apart, 3.5 texels wide, by measurement).
fn filtered(layer: u32, at: vec3<f32>) -> f32 {
    let quarter = 0.25 / f32(textureDimensions(shadow_maps).x);
    var lit = 0.0;
    for (var k = 0; k < 4; k = k + 1) {
        let offset = vec2<f32>(select(-quarter, quarter, (k & 1) == 1), select(-quarter, quarter, k >= 2));
        lit += textureSampleCompareLevel(shadow_maps, shadow_sampler, at.xy + offset, layer, at.z);
    }
    return lit * 0.25;
}

// The shadow pass: parts' depth as one light's layer sees them.
@vertex
fn vs_shadow(in: VertexInput, entity: Entity) -> @builtin(position) vec4<f32> {
    return shadow_layers.view_proj[shadow_pass.layer.x] * vec4<f32>(from_eye(entity, in.position), 1.0);
}
