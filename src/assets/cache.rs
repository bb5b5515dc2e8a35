//! Parsed files kept by path and content hash, so a reload parses again only what changed.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use std::hash::{Hash, Hasher};

use super::Limits;
use super::mtl::MtlFile;
use super::obj::ObjFile;
use crate::core::error::InputError;
use crate::core::texture::TextureImage;
use crate::scene::Groups;

/// Parsed files by path, each with a hash of the bytes it was parsed from: a reload parses
/// again only files whose content changed, and unchanged ones keep their identity (the same
/// `Arc`), which tells the renderer it has them already.
///
/// A cache belongs to one graphics device: its [`Limits`] decide which textures and meshes load.
#[derive(Default)]
pub struct AssetCache {
    pub(super) limits: Limits,
    /// By path and the reading of its groups, which decides the parts.
    pub(super) objs: HashMap<(PathBuf, Groups), (u64, Arc<ObjFile>)>,
    pub(super) mtls: HashMap<PathBuf, (u64, Arc<MtlFile>)>,
    pub(super) textures: HashMap<PathBuf, (u64, Arc<TextureImage>)>,
    pub(super) last_files: Vec<PathBuf>,
}

impl AssetCache {
    /// An empty cache for a device with these limits.
    pub fn new(limits: Limits) -> Self {
        Self {
            limits,
            ..Self::default()
        }
    }

    /// Every file the last load through this cache read or tried to read, the scene file
    /// first: also after a failed load, whose fixed files hot reload must then notice.
    pub fn last_files(&self) -> &[PathBuf] {
        &self.last_files
    }
}

fn content_hash(bytes: &[u8]) -> u64 {
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut hasher);
    hasher.finish()
}

/// Looks `key` up in `cache`, parsing `bytes` with `parse` when new or changed.
pub(super) fn cached<K: Hash + Eq + Clone, T>(
    cache: &mut HashMap<K, (u64, Arc<T>)>,
    key: &K,
    bytes: &[u8],
    parse: impl FnOnce(&[u8]) -> Result<T, InputError>,
) -> Result<Arc<T>, InputError> {
    let hash = content_hash(bytes);
    if let Some((known, value)) = cache.get(key)
        && *known == hash
    {
        return Ok(value.clone());
    }
    let value = Arc::new(parse(bytes)?);
    cache.insert(key.clone(), (hash, value.clone()));
    Ok(value)
}
