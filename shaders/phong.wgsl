// The lighting model of phong, in one place.
//
// Per fragment, for every light, exactly as the original program:
//   ambient  = La * Ka
//   diffuse  = Ld * Kd * max(N.L, 0)
//   specular = Ls * Ks * pow(max(R.V, 0), shininess),  R = reflect(-L, N)
// summed over lights, plus the emission Ke. With Blinn-Phong shading the specular term is
// pow(max(N.H, 0), shininess), H = normalize(L + V). A spot light's diffuse and specular are
// scaled by its cone: 1 within the inner angle, 0 beyond the outer, and in between
// (cos(angle) - cos(outer)) / (cos(inner) - cos(outer)), LearnOpenGL's soft edge. A diffuse map
// multiplies Ka and Kd, a specular map Ks, an emission map Ke; a textured part without one of
// them binds white in its place. An alpha map (MTL `map_d`) cuts the surface out where its red
// channel is below one half, in pipelines built with CUT_OUT; the fragment's alpha is the
// material's opacity, which the pipelines of blended parts blend by. A normal map (MTL `norm`,
// or `bump` made one at load) turns the normal per fragment in MikkTSpace's tangent space, as
// mikktspace.com gives its pixel shader. Surfaces are two-sided:
// seen from behind, the normal is turned toward the viewer. Per fragment by default; the
// vs_gouraud entry points evaluate the same terms per vertex instead.

// MAX_LIGHTS, the length of the light array, is written before this file by the renderer
// from the one number the Rust side holds (core::lighting::MAX_LIGHTS); LIGHT_COUNT, how many of them
// the scene uses, is set per pipeline.

struct Light {
    // xyz: position relative to the eye (w = 1) or the direction the light travels (w = 0).
    position: vec4<f32>,
    ambient: vec4<f32>,
    diffuse: vec4<f32>,
    specular: vec4<f32>,
    // Constant, linear, quadratic falloff; w = 1 when falloff applies.
    attenuation: vec4<f32>,
    // A spot light's axis (w = 1 for a spot light).
    spot_direction: vec4<f32>,
    // x: cos(inner angle), y: cos(outer angle).
    cone: vec4<f32>,
    // x: the light's first shadow layer, or -1 when it casts no shadows; y: 0 for one layer, 1
    // for a cube of six (a point light), 2 for cascades (a directional light), z of them.
    shadow: vec4<f32>,
}

// Positions reach the shader relative to the eye, which sits at the origin: `view_proj` turns
// and projects only. An object's translation and the eye come as high and low f32 parts of f64
// values, subtracted part by part, so a scene far from the origin keeps its precision.
struct Globals {
    view_proj: mat4x4<f32>,
    eye_high: vec4<f32>,
    eye_low: vec4<f32>,
    // xy: one pixel across and up, in clip space.
    pixel: vec4<f32>,
    lights: array<Light, MAX_LIGHTS>,
}

// One entity, an instance-rate vertex attribute per field: where it is and which material it
// has. Its translation comes as the high and low f32 parts of an f64.
struct Entity {
    // The model's 3x3 part (rotation and scale), as columns.
    @location(3) linear_x: vec3<f32>,
    @location(4) linear_y: vec3<f32>,
    @location(5) linear_z: vec3<f32>,
    @location(6) translation_high: vec3<f32>,
    @location(7) translation_low: vec3<f32>,
    // Its material's index in `materials`, times two, plus 1 when the model matrix mirrors (so
    // front faces wind the other way on screen): what the fragment stage gets of it.
    @location(8) surface: u32,
}

// A material, shared by index between the entities that have it.
struct Material {
    ambient: vec4<f32>,
    // w: the opacity.
    diffuse: vec4<f32>,
    // w: the Phong exponent.
    specular: vec4<f32>,
    emission: vec4<f32>,
}

@group(0) @binding(0) var<uniform> globals: Globals;
// Every material the drawn entities use; the fragment stage reads its own by the index the
// vertex stage passes on.
@group(1) @binding(0) var<storage, read> materials: array<Material>;

// What the lights of the scene the pipeline draws ask for, as pipeline-overridable constants, so
// the shader compiler knows the loop's count (and unrolls it) and leaves out the terms no light
// has: a spot's cone, falloff with distance; and which specular term the scene's shading takes.
override LIGHT_COUNT: u32 = 1u;
override SPOTS: bool = true;
override FALLOFF: bool = true;
override BLINN: bool = false;
// The parts drawn have an alpha map: fragments it covers less than half are left out.
override CUT_OUT: bool = false;

fn material_of(surface: u32) -> Material {
    return materials[surface / 2u];
}

fn mirrors(surface: u32) -> bool {
    return (surface & 1u) == 1u;
}

@group(2) @binding(0) var diffuse_map: texture_2d<f32>;
@group(2) @binding(1) var map_sampler: sampler;
@group(2) @binding(2) var specular_map: texture_2d<f32>;
@group(2) @binding(3) var emission_map: texture_2d<f32>;
@group(2) @binding(4) var alpha_map: texture_2d<f32>;
@group(2) @binding(5) var normal_map: texture_2d<f32>;

struct VertexInput {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct TexturedVertexInput {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

// A coloured mesh's vertex (`v x y z r g b`): its colour comes from a buffer of its own, which
// only scenes with coloured meshes make.
struct ColoredVertexInput {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(12) color: vec3<f32>,
}

// A normal-mapped mesh's vertex: its tangent, and in w the sign its bitangent takes, come from
// a buffer of their own, which only scenes with normal maps make.
struct NormalMappedVertexInput {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(13) tangent: vec4<f32>,
}

struct NormalMappedColoredVertexInput {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(12) color: vec3<f32>,
    @location(13) tangent: vec4<f32>,
}

struct VertexOutput {
    @builtin(position) clip: vec4<f32>,
    // Relative to the eye.
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(3) @interpolate(flat) surface: u32,
}

struct TexturedVertexOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) surface: u32,
}

struct ColoredVertexOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) surface: u32,
    @location(4) color: vec3<f32>,
}

// The normal and tangent are unit length at each vertex and interpolated as they are.
struct NormalMappedOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) surface: u32,
    @location(4) color: vec3<f32>,
    @location(5) tangent: vec4<f32>,
}

// Where a vertex is relative to the eye.
fn from_eye(entity: Entity, position: vec3<f32>) -> vec3<f32> {
    let offset = (entity.translation_high - globals.eye_high.xyz)
        + (entity.translation_low - globals.eye_low.xyz);
    return mat3x3<f32>(entity.linear_x, entity.linear_y, entity.linear_z) * position + offset;
}

fn largest_magnitude(v: vec3<f32>) -> f32 {
    return max(max(abs(v.x), abs(v.y)), abs(v.z));
}

// transpose(inverse(model)) from the cofactors of the model's 3x3: for columns a, b, c they are
// the columns b×c, c×a, a×b, the inverse-transpose times the determinant, whose size the
// normalisation after takes out and whose sign a mirroring matrix gives back. The columns are
// scaled first so their largest entry is 1, keeping the products in f32's range at any scale.
// Worked out here rather than sent: an instance record a third smaller.
fn normal_in_world(entity: Entity, normal: vec3<f32>) -> vec3<f32> {
    let linear = scaled_linear(entity);
    let side = select(1.0, -1.0, mirrors(entity.surface));
    return mat3x3<f32>(cross(linear[1], linear[2]), cross(linear[2], linear[0]), cross(linear[0], linear[1])) * normal * side;
}

// The model's 3x3, scaled so its largest entry is 1: directions it turns keep their way and
// stay in f32's range at any scale.
fn scaled_linear(entity: Entity) -> mat3x3<f32> {
    let largest = max(max(largest_magnitude(entity.linear_x), largest_magnitude(entity.linear_y)), largest_magnitude(entity.linear_z));
    return mat3x3<f32>(entity.linear_x / largest, entity.linear_y / largest, entity.linear_z / largest);
}

// Where a vertex lands, relative to the eye and on screen, and its normal.
fn place(entity: Entity, position: vec3<f32>, normal: vec3<f32>) -> VertexOutput {
    let from_eye = from_eye(entity, position);
    return VertexOutput(
        globals.view_proj * vec4<f32>(from_eye, 1.0),
        from_eye,
        normal_in_world(entity, normal),
        entity.surface,
    );
}

@vertex
fn vs_main(in: VertexInput, entity: Entity) -> VertexOutput {
    return place(entity, in.position, in.normal);
}

@vertex
fn vs_textured(in: TexturedVertexInput, entity: Entity) -> TexturedVertexOutput {
    let placed = place(entity, in.position, in.normal);
    return TexturedVertexOutput(placed.clip, placed.world_position, placed.normal, in.uv, placed.surface);
}

@vertex
fn vs_colored(in: ColoredVertexInput, entity: Entity) -> ColoredVertexOutput {
    let placed = place(entity, in.position, in.normal);
    return ColoredVertexOutput(placed.clip, placed.world_position, placed.normal, in.uv, placed.surface, in.color);
}

// A tangent goes with the surface, as positions do; a mirroring matrix turns the bitangent,
// which the fragment makes as a cross product, so its sign turns too.
fn normal_mapped(entity: Entity, position: vec3<f32>, normal: vec3<f32>, uv: vec2<f32>, tangent: vec4<f32>, color: vec3<f32>) -> NormalMappedOutput {
    let placed = place(entity, position, normal);
    let world_normal = safe_normalize(placed.normal, vec3<f32>(0.0, 0.0, 1.0));
    let world_tangent = safe_normalize(scaled_linear(entity) * tangent.xyz, vec3<f32>(0.0));
    let side = select(1.0, -1.0, mirrors(entity.surface));
    return NormalMappedOutput(placed.clip, placed.world_position, world_normal, uv, placed.surface, color, vec4<f32>(world_tangent, tangent.w * side));
}

@vertex
fn vs_normal_mapped(in: NormalMappedVertexInput, entity: Entity) -> NormalMappedOutput {
    return normal_mapped(entity, in.position, in.normal, in.uv, in.tangent, vec3<f32>(1.0));
}

@vertex
fn vs_normal_mapped_colored(in: NormalMappedColoredVertexInput, entity: Entity) -> NormalMappedOutput {
    return normal_mapped(entity, in.position, in.normal, in.uv, in.tangent, in.color);
}

// normalize() of a zero vector is NaN; a fallback keeps every pixel finite.
fn safe_normalize(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let length_squared = dot(v, v);
    if (length_squared > 1e-30 && length_squared < 1e30) {
        return v * inverseSqrt(length_squared);
    }
    return fallback;
}

// pow(0, 0) is undefined in WGSL; the Phong term takes it as 1.
fn phong_power(base: f32, exponent: f32) -> f32 {
    if (exponent == 0.0) {
        return 1.0;
    }
    return pow(base, exponent);
}

// BEGIN shadow_factor: the pipelines of a scene with shadows have shaders/shadows.wgsl here.
// How much of a light reaches `position`: all of it, in a scene without shadows.
fn shadow_factor(light: Light, position: vec3<f32>, to_light: vec3<f32>) -> f32 {
    return 1.0;
}
// END shadow_factor

// The lit terms before the maps and emission: the diffuse map tints ambient + diffuse, the
// specular map the specular term, so the two are kept apart.
struct Terms {
    ambient_diffuse: vec3<f32>,
    specular: vec3<f32>,
}

fn light_terms(material: Material, position: vec3<f32>, normal: vec3<f32>, view: vec3<f32>) -> Terms {
    var terms = Terms(vec3<f32>(0.0), vec3<f32>(0.0));
    for (var i = 0u; i < LIGHT_COUNT; i = i + 1u) {
        let light = globals.lights[i];
        var to_light = -light.position.xyz;
        var falloff = 1.0;
        if (light.position.w == 1.0) {
            to_light = light.position.xyz - position;
            if (FALLOFF && light.attenuation.w == 1.0) {
                let d = length(to_light);
                falloff = 1.0 / max(light.attenuation.x + light.attenuation.y * d + light.attenuation.z * d * d, 1e-30);
            }
        }
        // A light exactly on the surface has no direction: take the normal's, fully lit.
        let l = safe_normalize(to_light, normal);
        var cone = 1.0;
        // A light on the surface is as fully lit there as a point light's would be.
        if (SPOTS && light.spot_direction.w == 1.0 && dot(to_light, to_light) > 1e-30) {
            // A hard edge (inner = outer) is a step, not a division by zero.
            let width = max(light.cone.x - light.cone.y, 1e-7);
            cone = clamp((dot(-l, light.spot_direction.xyz) - light.cone.y) / width, 0.0, 1.0);
        }
        var highlight = 0.0;
        if (BLINN) {
            // Light exactly behind the point, along the view: no halfway direction, no highlight.
            highlight = max(dot(normal, safe_normalize(l + view, vec3<f32>(0.0))), 0.0);
        } else {
            highlight = max(dot(reflect(-l, normal), view), 0.0);
        }
        // Shadows, like the cone, take the direct light and leave the ambient.
        let direct = cone * shadow_factor(light, position, to_light);
        let ambient = light.ambient.rgb * material.ambient.rgb;
        let diffuse = light.diffuse.rgb * material.diffuse.rgb * max(dot(normal, l), 0.0) * direct;
        let specular = light.specular.rgb * material.specular.rgb * phong_power(highlight, material.specular.w) * direct;
        terms.ambient_diffuse += (ambient + diffuse) * falloff;
        terms.specular += specular * falloff;
    }
    return terms;
}

// The eye is at the origin of the positions the shader sees.
fn view_direction(position: vec3<f32>) -> vec3<f32> {
    return safe_normalize(-position, vec3<f32>(0.0, 0.0, 1.0));
}

// Front faces wind counter-clockwise; a mirroring model matrix turns that around on screen.
fn facing_viewer(front_facing: bool, surface: u32) -> bool {
    return front_facing != mirrors(surface);
}

// What the maps multiply each term by: white where a part has no maps.
struct Tints {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
    emission: vec3<f32>,
}

fn untinted() -> Tints {
    return Tints(vec3<f32>(1.0), vec3<f32>(1.0), vec3<f32>(1.0));
}

// Leaves the fragment out where the alpha map covers less than half of it. Sampled only in the
// pipelines of parts that have one; CUT_OUT is a constant, so the control flow stays uniform.
fn cut_out(uv: vec2<f32>) {
    if (CUT_OUT) {
        if (textureSample(alpha_map, map_sampler, uv).r < 0.5) {
            discard;
        }
    }
}

fn sample_maps(uv: vec2<f32>) -> Tints {
    let tints = Tints(
        textureSample(diffuse_map, map_sampler, uv).rgb,
        textureSample(specular_map, map_sampler, uv).rgb,
        textureSample(emission_map, map_sampler, uv).rgb,
    );
    cut_out(uv);
    return tints;
}

fn combine(material: Material, ambient_diffuse: vec3<f32>, specular: vec3<f32>, tints: Tints) -> vec4<f32> {
    return vec4<f32>(material.emission.rgb * tints.emission + ambient_diffuse * tints.diffuse + specular * tints.specular, material.diffuse.w);
}

fn shade(surface: u32, position: vec3<f32>, interpolated_normal: vec3<f32>, front_facing: bool, tints: Tints) -> vec4<f32> {
    let material = material_of(surface);
    let view = view_direction(position);
    var normal = safe_normalize(interpolated_normal, view);
    if (!facing_viewer(front_facing, surface)) {
        normal = -normal;
    }
    let terms = light_terms(material, position, normal, view);
    return combine(material, terms.ambient_diffuse, terms.specular, tints);
}

@fragment
fn fs_untextured(in: VertexOutput, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    return shade(in.surface, in.world_position, in.normal, front_facing, untinted());
}

@fragment
fn fs_textured(in: TexturedVertexOutput, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    return shade(in.surface, in.world_position, in.normal, front_facing, sample_maps(in.uv));
}

// A vertex colour multiplies the ambient and diffuse terms, as a diffuse map does.
@fragment
fn fs_colored(in: ColoredVertexOutput, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    var tints = sample_maps(in.uv);
    tints.diffuse *= in.color;
    return shade(in.surface, in.world_position, in.normal, front_facing, tints);
}

// The normal map's direction in the tangent space at the fragment: the tangent and normal as
// interpolated, unnormalised, and the bitangent their cross product times the sign, as MikkTSpace
// bakes it. The fragment's own normal where the map says nothing (a texel at the zero vector).
fn mapped_normal(in: NormalMappedOutput) -> vec3<f32> {
    let written = textureSample(normal_map, map_sampler, in.uv).xyz * 2.0 - 1.0;
    let bitangent = in.tangent.w * cross(in.normal, in.tangent.xyz);
    let turned = written.x * in.tangent.xyz + written.y * bitangent + written.z * in.normal;
    return safe_normalize(turned, in.normal);
}

@fragment
fn fs_normal_mapped(in: NormalMappedOutput, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    // Sampled before the alpha map may leave the fragment out, in uniform control flow.
    let normal = mapped_normal(in);
    var tints = sample_maps(in.uv);
    tints.diffuse *= in.color;
    return shade(in.surface, in.world_position, normal, front_facing, tints);
}

// Per-vertex (Gouraud) lighting: the same terms at each vertex, for both sides of the surface,
// interpolated across the triangle; the fragment only picks a side and applies the maps.
struct GouraudOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) front_ambient_diffuse: vec3<f32>,
    @location(1) front_specular: vec3<f32>,
    @location(2) back_ambient_diffuse: vec3<f32>,
    @location(3) back_specular: vec3<f32>,
    @location(4) uv: vec2<f32>,
    @location(5) @interpolate(flat) surface: u32,
}

@vertex
fn vs_gouraud(in: TexturedVertexInput, entity: Entity) -> GouraudOutput {
    return gouraud(entity, in.position, in.normal, in.uv);
}

// A vertex colour multiplies the ambient and diffuse terms at the vertex.
@vertex
fn vs_gouraud_colored(in: ColoredVertexInput, entity: Entity) -> GouraudOutput {
    var out = gouraud(entity, in.position, in.normal, in.uv);
    out.front_ambient_diffuse *= in.color;
    out.back_ambient_diffuse *= in.color;
    return out;
}

fn gouraud(entity: Entity, vertex_position: vec3<f32>, vertex_normal: vec3<f32>, uv: vec2<f32>) -> GouraudOutput {
    let material = material_of(entity.surface);
    let position = from_eye(entity, vertex_position);
    let view = view_direction(position);
    let normal = safe_normalize(normal_in_world(entity, vertex_normal), view);
    let front = light_terms(material, position, normal, view);
    let back = light_terms(material, position, -normal, view);
    var out: GouraudOutput;
    out.clip = globals.view_proj * vec4<f32>(position, 1.0);
    out.front_ambient_diffuse = front.ambient_diffuse;
    out.front_specular = front.specular;
    out.back_ambient_diffuse = back.ambient_diffuse;
    out.back_specular = back.specular;
    out.uv = uv;
    out.surface = entity.surface;
    return out;
}

fn shade_gouraud(in: GouraudOutput, front_facing: bool, tints: Tints) -> vec4<f32> {
    var ambient_diffuse = in.back_ambient_diffuse;
    var specular = in.back_specular;
    if (facing_viewer(front_facing, in.surface)) {
        ambient_diffuse = in.front_ambient_diffuse;
        specular = in.front_specular;
    }
    return combine(material_of(in.surface), ambient_diffuse, specular, tints);
}

@fragment
fn fs_gouraud_untextured(in: GouraudOutput, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    return shade_gouraud(in, front_facing, untinted());
}

@fragment
fn fs_gouraud_textured(in: GouraudOutput, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    return shade_gouraud(in, front_facing, sample_maps(in.uv));
}

// The edges overlay (`--edges`): each triangle's outline, drawn through vs_main with the
// triangles rasterized as lines, in one colour.
// Segments and points (OBJ `l` and `p`) are unlit: their material's diffuse colour, times the
// vertex colour where the mesh has them. A point is a square POINT_PIXELS wide on screen: its
// vertex comes four times, `corner` (±1 across, ±1 up) telling the copies apart, each moved half
// the width that way at the point's depth.
const POINT_PIXELS: f32 = 3.0;

struct UnlitOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) surface: u32,
    @location(1) color: vec3<f32>,
}

fn unlit(entity: Entity, position: vec3<f32>, color: vec3<f32>) -> UnlitOutput {
    let clip = globals.view_proj * vec4<f32>(from_eye(entity, position), 1.0);
    return UnlitOutput(clip, entity.surface, color);
}

fn square_corner(point: UnlitOutput, corner: vec2<f32>) -> UnlitOutput {
    let offset = corner * (0.5 * POINT_PIXELS) * globals.pixel.xy * point.clip.w;
    return UnlitOutput(point.clip + vec4<f32>(offset, 0.0, 0.0), point.surface, point.color);
}

@vertex
fn vs_line(@location(0) position: vec3<f32>, entity: Entity) -> UnlitOutput {
    return unlit(entity, position, vec3<f32>(1.0));
}

@vertex
fn vs_line_colored(@location(0) position: vec3<f32>, @location(12) color: vec3<f32>, entity: Entity) -> UnlitOutput {
    return unlit(entity, position, color);
}

@vertex
fn vs_point(@location(0) position: vec3<f32>, @location(2) corner: vec2<f32>, entity: Entity) -> UnlitOutput {
    return square_corner(unlit(entity, position, vec3<f32>(1.0)), corner);
}

@vertex
fn vs_point_colored(@location(0) position: vec3<f32>, @location(2) corner: vec2<f32>, @location(12) color: vec3<f32>, entity: Entity) -> UnlitOutput {
    return square_corner(unlit(entity, position, color), corner);
}

@fragment
fn fs_unlit(in: UnlitOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(material_of(in.surface).diffuse.rgb * in.color, 1.0);
}

@fragment
fn fs_edge() -> @location(0) vec4<f32> {
    return vec4<f32>(0.02, 0.02, 0.02, 1.0);
}
