//! An OBJ file read as a stream: cut into pieces as it arrives, each piece read in two passes
//! over the cores, with no core waiting for a window of pieces to finish.
//!
//! The first pass over a piece needs nothing but its bytes. The second needs every attribute
//! defined before the piece, so it may start as soon as the pieces before it are through their
//! first pass, not when all pieces in sight are. The calling thread reads the file and hands
//! out the passes to a worker a core; pieces are joined in file order, on the calling thread. A
//! few pieces a core are in flight at once: beside what it yields and its vertex attributes, a
//! file of any size costs a few megabytes.

use std::collections::{BTreeMap, VecDeque};
use std::io::{self, Read};
use std::sync::{Arc, Condvar, Mutex, RwLock, mpsc};

use glam::Vec3;

use super::Attributes;
use super::pieces::{Counts, PIECE_BYTES, PieceAttributes, StatementLine};
use crate::assets::LoadProgress;

/// How many bytes the stream is read by at a time while a piece's end is looked for.
const READ_BYTES: usize = 64 * 1024;

/// Cuts a stream into pieces after the first line end past [`PIECE_BYTES`] of each: where a
/// piece ends depends only on the bytes, never on how the stream delivers them.
pub(super) struct Cutter<R> {
    source: R,
    /// What was read past the last piece's end.
    carry: Vec<u8>,
    at_end: bool,
    /// Buffers of pieces done with, for the next pieces: a fresh one for each would cost the
    /// system pages to map, clear and unmap again.
    spare: Vec<Vec<u8>>,
    /// What a new piece's buffer holds at first: a piece and a read, or the whole of a
    /// smaller stream.
    first_capacity: usize,
}

impl<R: Read> Cutter<R> {
    /// Cuts `source`, which holds about `size` bytes.
    pub fn new(source: R, size: u64) -> Self {
        Self {
            source,
            carry: Vec::new(),
            at_end: false,
            spare: Vec::new(),
            first_capacity: (PIECE_BYTES + READ_BYTES).min(size as usize + 1),
        }
    }

    /// The next piece, or `None` once the stream is read.
    pub fn next_piece(&mut self) -> io::Result<Option<Vec<u8>>> {
        let mut piece = self
            .spare
            .pop()
            .unwrap_or_else(|| Vec::with_capacity(self.first_capacity));
        piece.extend_from_slice(&self.carry);
        self.carry.clear();
        let mut searched = PIECE_BYTES;
        loop {
            let line_end = piece
                .get(searched..)
                .and_then(|rest| rest.iter().position(|&b| b == b'\n'));
            if let Some(at) = line_end {
                let end = searched + at + 1;
                self.carry.extend_from_slice(&piece[end..]);
                piece.truncate(end);
                return Ok(Some(piece));
            }
            searched = searched.max(piece.len());
            if self.at_end {
                return Ok((!piece.is_empty()).then_some(piece));
            }
            let read = (&mut self.source)
                .take(READ_BYTES as u64)
                .read_to_end(&mut piece)?;
            self.at_end = read < READ_BYTES;
        }
    }

    /// A piece's buffer, done with.
    pub fn recycle(&mut self, mut bytes: Vec<u8>) {
        bytes.clear();
        self.spare.push(bytes);
    }
}

/// One pass over one piece, to be done by whichever thread is free.
pub(super) enum Job {
    Attributes {
        index: usize,
        bytes: Vec<u8>,
    },
    Faces {
        index: usize,
        bytes: Vec<u8>,
        statements: Vec<StatementLine>,
        start: PieceStart,
    },
}

/// Where one piece starts: what the file before it defined and left set.
#[derive(Clone, Copy, Debug)]
pub(super) struct PieceStart {
    pub first_line: usize,
    pub defined: Counts,
    pub smoothing_group: u32,
    pub faces_before: bool,
}

/// A pass done.
pub(super) enum Finished<F> {
    Attributes {
        index: usize,
        /// Boxed: the attributes' lists beside a face pass's few fields.
        read: Box<PieceAttributes>,
        bytes: Vec<u8>,
    },
    Faces {
        index: usize,
        read: F,
        bytes: Vec<u8>,
    },
}

/// The jobs waiting for a thread. Second passes go first: they finish pieces and free them.
#[derive(Default)]
struct Queue {
    jobs: Mutex<(VecDeque<Job>, bool)>,
    ready: Condvar,
}

impl Queue {
    fn push(&self, job: Job) {
        if let Ok(mut queue) = self.jobs.lock() {
            match job {
                Job::Faces { .. } => queue.0.push_front(job),
                Job::Attributes { .. } => queue.0.push_back(job),
            }
        }
        self.ready.notify_one();
    }

    fn try_take(&self) -> Option<Job> {
        self.jobs.lock().ok()?.0.pop_front()
    }

    /// The next job, waiting for one; `None` once the queue is closed.
    fn take(&self) -> Option<Job> {
        let mut queue = self.jobs.lock().ok()?;
        loop {
            if queue.1 {
                return None;
            }
            if let Some(job) = queue.0.pop_front() {
                return Some(job);
            }
            queue = self.ready.wait(queue).ok()?;
        }
    }

    fn close(&self) {
        if let Ok(mut queue) = self.jobs.lock() {
            queue.0.clear();
            queue.1 = true;
        }
        self.ready.notify_all();
    }
}

/// Closes the queue when a worker stops, panicking included: the others then stop too, and the
/// thread that waits for their results hears that none will come.
struct CloseOnDrop<'a>(&'a Queue);

impl Drop for CloseOnDrop<'_> {
    fn drop(&mut self) {
        self.0.close();
    }
}

/// One piece's attributes and how many of each the file defined before them.
#[derive(Clone)]
pub(super) struct Chunk {
    start: Counts,
    attributes: Arc<Attributes>,
}

/// The attributes of every piece read so far, in file order, each piece's list apart: faces
/// read them while later pieces are added.
#[derive(Default)]
struct AttributeTable(RwLock<Vec<Chunk>>);

/// A thread's copy of the table's chunks (shared, not copied), brought up to date before each
/// second pass.
#[derive(Default)]
struct LocalChunks(Vec<Chunk>);

impl LocalChunks {
    fn catch_up(&mut self, table: &AttributeTable) {
        if let Ok(chunks) = table.0.read() {
            let known = self.0.len();
            self.0.extend_from_slice(&chunks[known..]);
        }
    }
}

/// Attributes by their index in the file, for one second pass. Faces mostly use attributes
/// near them, so the chunk of the last lookup is tried first.
pub(super) struct AttributeLookup<'a> {
    chunks: &'a [Chunk],
    last: [std::cell::Cell<usize>; 3],
}

impl<'a> AttributeLookup<'a> {
    fn new(chunks: &'a [Chunk]) -> Self {
        Self {
            chunks,
            last: Default::default(),
        }
    }

    /// The chunk holding the `index`th attribute of one kind, and where in it. The index is
    /// one the file defined before the face that names it, so some chunk holds it.
    fn find(
        &self,
        kind: usize,
        index: u32,
        start: fn(&Counts) -> usize,
        len: fn(&Attributes) -> usize,
    ) -> (&'a Attributes, usize) {
        let index = index as usize;
        let holds = |chunk: &Chunk| {
            let first = start(&chunk.start);
            index >= first && index < first + len(&chunk.attributes)
        };
        let last = self.last[kind].get();
        let at = match self.chunks.get(last) {
            Some(chunk) if holds(chunk) => last,
            _ => {
                let at = self
                    .chunks
                    .partition_point(|chunk| start(&chunk.start) <= index)
                    - 1;
                self.last[kind].set(at);
                at
            }
        };
        let chunk = &self.chunks[at];
        (&chunk.attributes, index - start(&chunk.start))
    }

    /// The position, with its colour where its piece has coloured positions.
    pub fn position(&self, index: u32) -> (Vec3, Option<[f32; 3]>) {
        let (attributes, at) = self.find(0, index, |c| c.positions, |a| a.positions.len());
        (attributes.positions[at], attributes.colors.get(at).copied())
    }

    pub fn uv(&self, index: u32) -> [f32; 2] {
        let (attributes, at) = self.find(1, index, |c| c.uvs, |a| a.uvs.len());
        attributes.uvs[at]
    }

    pub fn normal(&self, index: u32) -> Vec3 {
        let (attributes, at) = self.find(2, index, |c| c.normals, |a| a.normals.len());
        attributes.normals[at]
    }
}

/// Runs both passes over the pieces of `cutter`'s stream on the cores, `faces` being the second
/// (the first is [`read_attributes`](super::pieces::read_attributes)). What they find comes to
/// `on_attributes` and `on_faces`, each in file order, on this thread: `on_attributes` says
/// where the piece starts and whether the reading goes on after it, and `on_faces` may stop it
/// with an error.
pub(super) fn read_pieces<R: Read, P, F: Send, E>(
    cutter: &mut Cutter<R>,
    faces: &P,
    progress: Option<&LoadProgress>,
    mut on_attributes: impl FnMut(&mut PieceAttributes) -> (PieceStart, bool),
    mut on_faces: impl FnMut(F) -> Result<(), E>,
    read_error: impl Fn(io::Error) -> E,
) -> Result<(), E>
where
    P: Fn(&[u8], &[StatementLine], PieceStart, &AttributeLookup<'_>) -> F + Sync,
{
    let queue = Queue::default();
    let mut next = Next::default();
    for _ in 0..2 {
        next.read_piece(cutter, &queue).map_err(&read_error)?;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // A file of one piece, or a machine of one core, is read on this thread. Otherwise this
    // thread only reads the file and hands out passes: were it to take passes itself, the
    // workers would wait for the next ones while it was busy.
    let workers = if next.read < 2 || cores < 2 { 0 } else { cores };
    let in_flight = (4 * cores).max(8);
    let table = AttributeTable::default();
    let (sender, results) = mpsc::channel::<Finished<F>>();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            let (queue, table, sender) = (&queue, &table, sender.clone());
            scope.spawn(move || {
                let _close = CloseOnDrop(queue);
                let mut chunks = LocalChunks::default();
                while let Some(job) = queue.take() {
                    let done = run(job, faces, progress, table, &mut chunks);
                    if sender.send(done).is_err() {
                        break;
                    }
                }
            });
        }
        drop(sender);
        let mut own_chunks = LocalChunks::default();
        let mut first_passes: BTreeMap<usize, (PieceAttributes, Vec<u8>)> = BTreeMap::new();
        let mut second_passes: BTreeMap<usize, F> = BTreeMap::new();
        // Hands out passes and joins their results until the pieces are through or one fails.
        let mut coordinate = || -> Result<(), E> {
            loop {
                while next.may_read(in_flight) {
                    next.read_piece(cutter, &queue).map_err(&read_error)?;
                }
                if next.is_through() {
                    return Ok(());
                }
                let own_job = if workers == 0 { queue.try_take() } else { None };
                let done = match own_job {
                    Some(job) => run(job, faces, progress, &table, &mut own_chunks),
                    None => match results.recv() {
                        Ok(done) => done,
                        // Every worker stopped with passes still to come: one panicked, and the
                        // scope passes its panic on.
                        Err(_) => return Ok(()),
                    },
                };
                match done {
                    Finished::Attributes { index, read, bytes } => {
                        first_passes.insert(index, (*read, bytes));
                        next.start_second_passes(
                            &mut first_passes,
                            &mut on_attributes,
                            &table,
                            &queue,
                        );
                    }
                    Finished::Faces { index, read, bytes } => {
                        cutter.recycle(bytes);
                        second_passes.insert(index, read);
                        while let Some(read) = second_passes.remove(&next.joined) {
                            next.joined += 1;
                            on_faces(read)?;
                        }
                    }
                }
            }
        };
        let outcome = coordinate();
        queue.close();
        outcome
    })
}

/// How far the pieces have got: read from the stream, through their first pass in order, and
/// joined after their second.
#[derive(Default)]
struct Next {
    read: usize,
    started: usize,
    joined: usize,
    /// The piece whose first pass met a line it cannot read: none after it is read.
    stopped_after: Option<usize>,
    /// The stream has no piece left.
    all_read: bool,
}

impl Next {
    /// Queues the stream's next piece for its first pass, or notes that none is left.
    fn read_piece<R: Read>(&mut self, cutter: &mut Cutter<R>, queue: &Queue) -> io::Result<()> {
        match cutter.next_piece()? {
            Some(bytes) => {
                queue.push(Job::Attributes {
                    index: self.read,
                    bytes,
                });
                self.read += 1;
            }
            None => self.all_read = true,
        }
        Ok(())
    }

    /// Whether another piece is to be read now: one is left, none stopped the reading, and
    /// fewer than `in_flight` are read but not joined.
    fn may_read(&self, in_flight: usize) -> bool {
        !self.all_read && self.stopped_after.is_none() && self.read - self.joined < in_flight
    }

    /// Every piece there is to read has been joined.
    fn is_through(&self) -> bool {
        let last = self.stopped_after.map_or(self.read, |piece| piece + 1);
        (self.all_read || self.stopped_after.is_some()) && self.joined == last
    }

    /// Gives each piece whose first pass is through, in file order, to `on_attributes`, puts
    /// its attributes in the table and queues its second pass; none after a piece that stops
    /// the reading.
    fn start_second_passes(
        &mut self,
        first_passes: &mut BTreeMap<usize, (PieceAttributes, Vec<u8>)>,
        on_attributes: &mut impl FnMut(&mut PieceAttributes) -> (PieceStart, bool),
        table: &AttributeTable,
        queue: &Queue,
    ) {
        while self.stopped_after.is_none()
            && let Some((mut read, bytes)) = first_passes.remove(&self.started)
        {
            let (start, go_on) = on_attributes(&mut read);
            let statements = std::mem::take(&mut read.statements);
            if Counts::of(&read.attributes) != Counts::default()
                && let Ok(mut chunks) = table.0.write()
            {
                chunks.push(Chunk {
                    start: start.defined,
                    attributes: Arc::new(std::mem::take(&mut read.attributes)),
                });
            }
            queue.push(Job::Faces {
                index: self.started,
                bytes,
                statements,
                start,
            });
            if !go_on {
                self.stopped_after = Some(self.started);
            }
            self.started += 1;
        }
    }
}

/// One pass, on the thread that took it.
fn run<F>(
    job: Job,
    faces: &impl Fn(&[u8], &[StatementLine], PieceStart, &AttributeLookup<'_>) -> F,
    progress: Option<&LoadProgress>,
    table: &AttributeTable,
    chunks: &mut LocalChunks,
) -> Finished<F> {
    match job {
        Job::Attributes { index, bytes } => Finished::Attributes {
            index,
            read: Box::new(super::pieces::read_attributes(&bytes, progress)),
            bytes,
        },
        Job::Faces {
            index,
            bytes,
            statements,
            start,
        } => {
            chunks.catch_up(table);
            let read = faces(&bytes, &statements, start, &AttributeLookup::new(&chunks.0));
            if let Some(progress) = progress {
                progress.add(bytes.len());
            }
            Finished::Faces { index, read, bytes }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_end_at_line_ends_and_cover_the_stream() {
        let line = b"v 0.125 0.25 0.5\n";
        let bytes: Vec<u8> = line
            .iter()
            .copied()
            .cycle()
            .take(line.len() * 40_000)
            .collect();
        // Delivered a few bytes at a time, the pieces are those of the whole.
        struct Trickle<'a>(&'a [u8]);
        impl Read for Trickle<'_> {
            fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
                let n = buf.len().min(self.0.len()).min(7);
                buf[..n].copy_from_slice(&self.0[..n]);
                self.0 = &self.0[n..];
                Ok(n)
            }
        }
        let cut = |source: &mut dyn Read| {
            let mut cutter = Cutter::new(source, bytes.len() as u64);
            std::iter::from_fn(|| cutter.next_piece().unwrap()).collect::<Vec<_>>()
        };
        let pieces = cut(&mut &bytes[..]);
        assert_eq!(pieces, cut(&mut Trickle(&bytes)));
        assert!(pieces.len() > 2, "{} pieces", pieces.len());
        assert_eq!(pieces.concat(), bytes);
        for piece in &pieces[..pieces.len() - 1] {
            assert_eq!(piece.last(), Some(&b'\n'));
            assert!(piece.len() >= PIECE_BYTES);
            assert!(!piece[PIECE_BYTES..piece.len() - 1].contains(&b'\n'));
        }
        assert_eq!(cut(&mut &b"v 0 0 0"[..]), vec![b"v 0 0 0".to_vec()]);
        assert!(cut(&mut &b""[..]).is_empty());
    }
}
