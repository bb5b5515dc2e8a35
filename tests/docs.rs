//! The examples in the documentation are real scenes.

mod common;

use std::path::Path;

use phong::scene::{LightDesc, MaterialDesc, parse_scene_desc};

/// The ```ron blocks of a Markdown file.
fn ron_blocks(markdown: &str) -> Vec<String> {
    markdown
        .split("```ron\n")
        .skip(1)
        .map(|rest| rest.split("```").next().unwrap().to_string())
        .collect()
}

#[test]
fn the_scene_format_example_parses_with_every_field_it_shows() {
    let path = common::repo().join("docs/scene-format.md");
    let blocks = ron_blocks(&std::fs::read_to_string(&path).unwrap());
    assert_eq!(blocks.len(), 1);
    let desc = parse_scene_desc(&blocks[0], &path).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        matches!(desc.lights[0], LightDesc::Point(ref p) if p.attenuation == Some([1.0, 0.09, 0.032]))
    );
    assert!(matches!(desc.lights[1], LightDesc::Directional(_)));
    let parts = &desc.objects[0].parts;
    assert!(
        matches!(&parts["shortBox"], MaterialDesc::Inline(m) if m.texture.as_deref() == Some(Path::new("wood.png")))
    );
}

#[test]
fn the_readme_scene_loads_from_the_scenes_folder() {
    let readme = std::fs::read_to_string(common::repo().join("README.md")).unwrap();
    let blocks = ron_blocks(&readme);
    assert_eq!(blocks.len(), 1);
    let path = common::repo().join("scenes/readme-example.ron");
    let desc = parse_scene_desc(&blocks[0], &path).unwrap_or_else(|e| panic!("{e}"));
    phong::assets::load_scene_assets(desc, &path).unwrap_or_else(|e| panic!("{e}"));
}
