//! The instance buffers draws read entities from: each holds the records of a list of slots in
//! draw order (the instances the camera sees, for the main pass; the casters in a shadow layer's
//! view, for that layer), as instance-rate vertex attributes. A list that changes is written
//! whole, and so is one most of whose records changed; a list that stays, only where a record
//! in it changed, in contiguous runs.

use crate::render::Gpu;
use crate::render::gpu_types::InstanceRaw;

/// Slots this close together go up in one write, the unchanged ones between them included:
/// a few hundred bytes more beat another write call.
pub(super) const MERGE_GAP: u32 = 8;

/// What slot marks a slot that is not in the list.
const ABSENT: u32 = u32::MAX;

const RECORD: usize = std::mem::size_of::<InstanceRaw>();

#[derive(Default)]
pub(super) struct InstanceRecords {
    pub buffer: Option<wgpu::Buffer>,
    /// The slots whose records the buffer holds, in its order.
    order: Vec<u32>,
    /// By slot: where in `order` it is, or [`ABSENT`].
    place_of: Vec<u32>,
}

/// What bringing an instance buffer up to date took.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Sent {
    pub writes: u64,
    pub buffers: u64,
}

impl InstanceRecords {
    /// Makes the buffer hold `records` (by slot) of the slots in `order`: written whole where
    /// the order is new or most of what it holds changed, else only the records of `changed`
    /// slots (those written since the last call) that it holds, in runs.
    pub fn update(
        &mut self,
        gpu: &Gpu,
        label: &str,
        order: Vec<u32>,
        records: &[InstanceRaw],
        changed: &[u32],
    ) -> Sent {
        self.write(gpu, label, order, records, Some(changed))
    }

    /// Makes the buffer hold `records` (by slot) of the slots in `order`, written whole: for a
    /// list whose records may have changed while nothing was told of it.
    pub fn write_whole(
        &mut self,
        gpu: &Gpu,
        label: &str,
        order: Vec<u32>,
        records: &[InstanceRaw],
    ) -> Sent {
        self.write(gpu, label, order, records, None)
    }

    /// `update`, or with no `changed` list, `write_whole`.
    fn write(
        &mut self,
        gpu: &Gpu,
        label: &str,
        order: Vec<u32>,
        records: &[InstanceRaw],
        changed: Option<&[u32]>,
    ) -> Sent {
        let new_order = order != self.order || self.buffer.is_none();
        if new_order {
            self.place_of.clear();
            for (place, &slot) in order.iter().enumerate() {
                let at = slot as usize;
                if self.place_of.len() <= at {
                    self.place_of.resize(at + 1, ABSENT);
                }
                self.place_of[at] = place as u32;
            }
            self.order = order;
        }
        if self.order.is_empty() {
            return Sent::default();
        }
        let buffers = grow(
            gpu,
            &mut self.buffer,
            label,
            (self.order.len() * RECORD) as u64,
        );
        let buffer = self.buffer.as_ref().expect("grown above");
        // With every entity moving, finding and sorting the runs costs more than the one write.
        let Some(changed) =
            changed.filter(|changed| !new_order && 2 * changed.len() < self.order.len())
        else {
            write_gathered(gpu, buffer, 0, &self.order, records);
            return Sent { writes: 1, buffers };
        };
        let mut places: Vec<u32> = changed
            .iter()
            .filter_map(|&slot| self.place_of.get(slot as usize).copied())
            .filter(|&place| place != ABSENT)
            .collect();
        places.sort_unstable();
        places.dedup();
        let mut writes = 0;
        for run in places.chunk_by(|a, b| b - a <= MERGE_GAP) {
            let (first, last) = (run[0] as usize, run[run.len() - 1] as usize);
            write_gathered(gpu, buffer, first, &self.order[first..=last], records);
            writes += 1;
        }
        Sent { writes, buffers }
    }
}

/// Writes the records of `slots` into `buffer` from place `first` on, gathered straight into
/// the queue's staging memory: no copy of them on the heap beside the records.
fn write_gathered(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    first: usize,
    slots: &[u32],
    records: &[InstanceRaw],
) {
    let size = wgpu::BufferSize::new((slots.len() * RECORD) as u64).expect("not empty");
    if let Some(mut staging) = gpu
        .queue
        .write_buffer_with(buffer, (first * RECORD) as u64, size)
    {
        let (into, _) = staging.slice(..).into_chunks::<RECORD>();
        into.write_iter(
            slots
                .iter()
                .map(|&slot| bytemuck::cast::<InstanceRaw, [u8; RECORD]>(records[slot as usize])),
        );
    }
}

/// Makes `buffer` hold `size` bytes, made again (twice as large, within the device's largest)
/// where it does not; how many buffers it made.
fn grow(gpu: &Gpu, buffer: &mut Option<wgpu::Buffer>, label: &str, size: u64) -> u64 {
    if buffer.as_ref().is_some_and(|b| b.size() >= size) {
        return 0;
    }
    let largest = gpu.device.limits().max_buffer_size;
    *buffer = Some(gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.next_power_of_two().min(largest).max(size),
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    }));
    1
}
