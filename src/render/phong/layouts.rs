//! The records `gpu_types` lays out for the GPU against the structs of the shader that reads
//! them: every field at the offset the shader expects, every attribute at its location. Here,
//! beside the shader, so that `gpu_types` needs nothing of the pass that uses it.

use std::mem::{offset_of, size_of};

use crate::render::gpu_types::*;

/// A struct's size and its fields' names and offsets, as Rust lays them out.
macro_rules! layout {
    ($name:ident: $($field:ident),+) => {
        (
            stringify!($name),
            size_of::<$name>() as u32,
            vec![$((stringify!($field), offset_of!($name, $field) as u32)),+],
        )
    };
}

/// The instance record is the shader's `Entity`: each attribute at its field, in order of
/// location, packed to 64 bytes.
#[test]
fn instance_attributes_lie_on_the_record_fields() {
    assert_eq!(size_of::<InstanceRaw>(), 64);
    let attributes = InstanceRaw::attributes(3);
    let offsets: Vec<u64> = attributes.iter().map(|a| a.offset).collect();
    assert_eq!(offsets, [0, 12, 24, 36, 48, 60]);
    let locations: Vec<u32> = attributes.iter().map(|a| a.shader_location).collect();
    assert_eq!(locations, (3..9).collect::<Vec<_>>());
    let module = naga::front::wgsl::parse_str(&super::shader_source()).expect("the shader parses");
    let (_, entity) = module
        .types
        .iter()
        .find(|(_, ty)| ty.name.as_deref() == Some("Entity"))
        .expect("the shader's Entity");
    let naga::TypeInner::Struct { members, .. } = &entity.inner else {
        panic!("Entity is a struct");
    };
    let bound: Vec<Option<naga::Binding>> = members.iter().map(|m| m.binding.clone()).collect();
    for (binding, attribute) in bound.iter().zip(&attributes) {
        assert!(
            matches!(binding, Some(naga::Binding::Location { location, .. }) if *location == attribute.shader_location),
            "{binding:?} against {attribute:?}"
        );
    }
    assert_eq!(bound.len(), attributes.len());
}

/// Every uniform struct matches the shader's own: naga reads `shaders/phong.wgsl` as the
/// device gets it, with and without `shadows.wgsl`, and lays its structs out by the WGSL
/// rules.
#[test]
fn layouts_match_the_shader_as_naga_reads_it() {
    for source in [super::shader_source(), super::shadowed_shader_source()] {
        check_layouts(&source);
    }
}

fn check_layouts(source: &str) {
    let module = naga::front::wgsl::parse_str(source).expect("the shader parses");
    // Bindings, stages and types, as the device would check them.
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .expect("the shader validates");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let rust = [
        layout!(
            LightRaw: position,
            ambient,
            diffuse,
            specular,
            attenuation,
            spot_direction,
            cone,
            shadow
        ),
        layout!(GlobalsRaw: view_proj, eye_high, eye_low, pixel, lights),
        layout!(MaterialRaw: ambient, diffuse, specular, emission),
    ];
    for (rust_name, size, fields) in rust {
        let shader_name = rust_name.trim_end_matches("Raw");
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, ty)| ty.name.as_deref() == Some(shader_name))
            .unwrap_or_else(|| panic!("no struct {shader_name} in the shader"));
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{shader_name} is not a struct");
        };
        let shader_fields: Vec<(&str, u32)> = members
            .iter()
            .map(|m| (m.name.as_deref().unwrap_or(""), m.offset))
            .collect();
        assert_eq!(shader_fields, fields, "{shader_name}: fields and offsets");
        assert_eq!(layouter[handle].size, size, "{shader_name}: size");
    }
}
