//! The two passes over a piece of an OBJ file, and the joining of what they make.
//!
//! A face may use any vertex defined before it, so faces cannot be built until every earlier
//! attribute is known. The first pass reads a piece's `v`, `vt` and `vn` lines (most of a
//! file's numbers) and what the second needs to start the next piece where this one left off:
//! its line count, whether it has faces, its last smoothing group. The second pass builds the
//! piece's faces against the attributes before them; pieces are joined in order (`stream`
//! schedules both passes over the cores).
//!
//! Pieces are cut by size alone, never by the number of cores, so a file reads the same on
//! every machine.

use std::sync::Mutex;

use super::lexer::{self, Statement};
use super::{Attributes, LoadProgress};
use crate::assets::lines::{self, LineError};
use crate::core::mesh::MeshData;

/// About how many bytes one piece holds: a few per core even for a file of a few megabytes, and
/// so many lines that the state carried between pieces costs nothing beside them.
pub(super) const PIECE_BYTES: usize = 256 * 1024;

/// What the first pass learns from one piece.
#[derive(Default)]
pub(super) struct PieceAttributes {
    pub attributes: Attributes,
    /// Line ends in the piece: where the next one's line numbers start.
    pub line_ends: usize,
    /// The lines left to the second pass, in order.
    pub statements: Vec<StatementLine>,
    /// The piece's first line that is not blank or a comment, counted from 1 at the piece's
    /// start, and its keyword: what a file of no OBJ statement is told about.
    pub first_line: Option<(usize, String)>,
    pub has_attributes: bool,
    pub has_faces: bool,
    /// The group of the piece's last valid `s` line.
    pub last_smoothing_group: Option<u32>,
    /// The first attribute line that cannot be read: its line number counted from 1 at the
    /// piece's start, and what is wrong. The piece is read no further.
    pub error: Option<(usize, LineError)>,
}

/// A line that is not an attribute, for the second pass: where it lies in its piece, its line
/// number counted from 1 at the piece's start, and how many of each attribute the piece
/// defined before it. Offsets and counts within a piece fit 32 bits.
#[derive(Clone, Copy, Debug)]
pub(super) struct StatementLine {
    pub start: u32,
    pub end: u32,
    pub line: u32,
    pub defined: [u32; 3],
}

/// The first pass over one piece.
pub(super) fn read_attributes(piece: &[u8], progress: Option<&LoadProgress>) -> PieceAttributes {
    let mut read = PieceAttributes {
        line_ends: memchr::memchr_iter(b'\n', piece).count(),
        ..PieceAttributes::default()
    };
    for (line, content) in lines::lines(piece) {
        let (keyword, _) = lines::split_keyword(content);
        read.first_line
            .get_or_insert_with(|| (line, String::from_utf8_lossy(keyword).into_owned()));
        let attributes = &mut read.attributes;
        let statement = match keyword {
            b"v" | b"vt" | b"vn" => lexer::statement(content),
            _ => {
                let start = content.as_ptr() as usize - piece.as_ptr() as usize;
                read.statements.push(StatementLine {
                    start: start as u32,
                    end: (start + content.len()) as u32,
                    line: line as u32,
                    defined: [
                        attributes.positions.len(),
                        attributes.uvs.len(),
                        attributes.normals.len(),
                    ]
                    .map(|count| count as u32),
                });
                match keyword {
                    b"f" => read.has_faces = true,
                    b"s" => {
                        if let Ok(Statement::Smoothing(Some(group))) = lexer::statement(content) {
                            read.last_smoothing_group = Some(group);
                        }
                    }
                    _ => {}
                }
                continue;
            }
        };
        read.has_attributes = true;
        match statement {
            Ok(Statement::Position(p, color)) => attributes.push_position(p, color),
            Ok(Statement::TexCoord(uv)) => attributes.uvs.push(uv),
            Ok(Statement::Normal(n)) => attributes.normals.push(n),
            Ok(_) => {}
            Err(error) => {
                read.error = Some((line, error));
                break;
            }
        }
    }
    // Kept until the file is read: none keeps the spare room it grew with.
    read.attributes.positions.shrink_to_fit();
    read.attributes.colors.shrink_to_fit();
    read.attributes.uvs.shrink_to_fit();
    read.attributes.normals.shrink_to_fit();
    if let Some(progress) = progress {
        progress.add(piece.len());
    }
    read
}

/// How many of each attribute a file defines before some line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Counts {
    pub positions: usize,
    pub uvs: usize,
    pub normals: usize,
}

impl Counts {
    pub fn of(attributes: &Attributes) -> Self {
        Self {
            positions: attributes.positions.len(),
            uvs: attributes.uvs.len(),
            normals: attributes.normals.len(),
        }
    }

    /// The counts at a statement line of a piece that starts at these.
    pub fn at(self, line: &StatementLine) -> Self {
        let [positions, uvs, normals] = line.defined.map(|count| count as usize);
        self.plus(Self {
            positions,
            uvs,
            normals,
        })
    }

    pub fn plus(self, other: Self) -> Self {
        Self {
            positions: self.positions + other.positions,
            uvs: self.uvs + other.uvs,
            normals: self.normals + other.normals,
        }
    }
}

/// `work` on each item, over the cores, the results in the items' order. On one core, or for
/// one item, it runs on this thread.
pub(in crate::assets) fn in_parallel<T: Send, R: Send>(
    items: Vec<T>,
    work: impl Fn(T) -> R + Sync,
) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len());
    if threads <= 1 {
        return items.into_iter().map(work).collect();
    }
    // Items are a piece of a file or a part's mesh: taking one under a lock costs nothing
    // beside working on it.
    let queue = Mutex::new(items.into_iter().enumerate());
    let next = || queue.lock().map_or(None, |mut queue| queue.next());
    let mut results: Vec<(usize, R)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    while let Some((at, item)) = next() {
                        done.push((at, work(item)));
                    }
                    done
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|worker| {
                worker
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    });
    results.sort_unstable_by_key(|&(at, _)| at);
    results.into_iter().map(|(_, result)| result).collect()
}

/// Each part's segments as one mesh, parts over the cores. The first segment grows, a quarter
/// of the part at a time, and takes in the others in turn, each freed once copied: at the peak
/// the meshes are held once and a quarter of a part a core twice. Growing by a segment at a
/// time would hold less but copy the mesh again for every segment.
pub(super) fn concatenated(parts: Vec<Vec<MeshData>>) -> Vec<MeshData> {
    in_parallel(parts, joined_mesh)
}

fn joined_mesh(segments: Vec<MeshData>) -> MeshData {
    let vertex_count: usize = segments.iter().map(|s| s.vertices.len()).sum();
    let index_count: usize = segments.iter().map(|s| s.indices.len()).sum();
    let mut segments = segments.into_iter();
    let mut mesh = segments.next().unwrap_or_default();
    for segment in segments {
        let base = mesh.vertices.len() as u32;
        if !segment.colors.is_empty() || !mesh.colors.is_empty() {
            // Vertices of a segment without colours are white beside those with.
            mesh.colors.resize(mesh.vertices.len(), [1.0; 3]);
            grow_for(&mut mesh.colors, segment.vertices.len(), vertex_count);
            mesh.colors
                .extend((0..segment.vertices.len()).map(|k| segment.color(k)));
        }
        grow_for(&mut mesh.vertices, segment.vertices.len(), vertex_count);
        mesh.vertices.extend_from_slice(&segment.vertices);
        grow_for(&mut mesh.indices, segment.indices.len(), index_count);
        mesh.indices
            .extend(segment.indices.iter().map(|index| index + base));
        mesh.lines
            .extend(segment.lines.iter().map(|index| index + base));
        mesh.points
            .extend(segment.points.iter().map(|index| index + base));
        mesh.has_uvs |= segment.has_uvs;
    }
    mesh
}

/// Makes room in `list` for `more` items, growing it by a quarter of the `total` it will hold.
fn grow_for<T>(list: &mut Vec<T>, more: usize, total: usize) {
    if list.capacity() - list.len() < more {
        let step = more.max(total.div_ceil(4)).min(total - list.len());
        list.reserve_exact(step);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_results_come_in_the_items_order() {
        let items: Vec<usize> = (0..1000).collect();
        let squares = in_parallel(items.clone(), |i| i * i);
        assert_eq!(squares, items.iter().map(|i| i * i).collect::<Vec<_>>());
    }
}
