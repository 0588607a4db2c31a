//! A small, dependency-free 64-bit FNV-1a hash used to fingerprint particle states and scenes.

/// Incremental 64-bit FNV-1a hasher. Not cryptographic: it detects any change of bits, which is
/// what the determinism checks (same scene, same thread count → same hash) need.
#[derive(Debug, Clone, Copy)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv64 {
    /// A fresh hasher.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feeds the bit pattern of an `f64` (so `-0.0` and `0.0` differ, as they should here).
    pub fn write_f64(&mut self, x: f64) {
        self.write(&x.to_bits().to_le_bytes());
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }

    /// Hash of a byte string in one call.
    pub fn of(bytes: &[u8]) -> u64 {
        let mut h = Self::new();
        h.write(bytes);
        h.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_vectors() {
        // Reference values of FNV-1a 64 (Fowler/Noll/Vo test suite).
        assert_eq!(Fnv64::of(b""), 0xcbf29ce484222325);
        assert_eq!(Fnv64::of(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(Fnv64::of(b"foobar"), 0x85944171f73967e8);
    }
}
