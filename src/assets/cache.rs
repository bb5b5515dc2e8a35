//! Parsed files kept by path and content hash, so a reload parses again only what changed.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::obj::ObjFile;
use crate::core::error::InputError;
use crate::core::material::Material;
use crate::core::texture::TextureImage;

/// Parsed files by path, each with a hash of the bytes it was parsed from: a reload parses
/// again only files whose content changed, and unchanged ones keep their identity (the same
/// `Arc`), which tells the renderer it has them already.
#[derive(Default)]
pub struct AssetCache {
    pub(super) objs: HashMap<PathBuf, (u64, Arc<ObjFile>)>,
    pub(super) mtls: HashMap<PathBuf, (u64, Arc<HashMap<String, Material>>)>,
    pub(super) textures: HashMap<PathBuf, (u64, Arc<TextureImage>)>,
    pub(super) last_files: Vec<PathBuf>,
}

impl AssetCache {
    /// Every file the last load through this cache read or tried to read, the scene file
    /// first: also after a failed load, whose fixed files hot reload must then notice.
    pub fn last_files(&self) -> &[PathBuf] {
        &self.last_files
    }
}

fn content_hash(bytes: &[u8]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut hasher);
    hasher.finish()
}

/// Looks `path` up in `cache`, parsing its bytes with `parse` when new or changed.
pub(super) fn cached<T>(
    cache: &mut HashMap<PathBuf, (u64, Arc<T>)>,
    path: &Path,
    bytes: &[u8],
    parse: impl FnOnce(&[u8]) -> Result<T, InputError>,
) -> Result<Arc<T>, InputError> {
    let hash = content_hash(bytes);
    if let Some((known, value)) = cache.get(path)
        && *known == hash
    {
        return Ok(value.clone());
    }
    let value = Arc::new(parse(bytes)?);
    cache.insert(path.to_path_buf(), (hash, value.clone()));
    Ok(value)
}
