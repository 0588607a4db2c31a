//! Memory accounting: the bytes a value holds on the heap.

use runup_state::Particles;

/// Bytes a value holds on the heap in its buffers (their capacities, one level deep).
pub(crate) trait HeapBytes {
    /// The bytes.
    fn heap_bytes(&self) -> usize;
}

impl<T> HeapBytes for Vec<T> {
    fn heap_bytes(&self) -> usize {
        self.capacity() * std::mem::size_of::<T>()
    }
}

impl HeapBytes for Particles {
    fn heap_bytes(&self) -> usize {
        self.columns().iter().map(|c| c.heap_bytes()).sum()
    }
}
