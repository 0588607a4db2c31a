//! The one little-endian byte codec: checkpoints, their sections and the ranks' wire.
//!
//! [`Encoder`] appends values; [`Decoder`] reads them back and answers `None` past the end
//! (or for a value that is not one, such as an unknown particle kind), so a reader of a file
//! refuses damaged bytes and a reader of the wire, whose peer is this same program, panics.

use crate::{Kind, Vec3};

/// A value with a fixed little-endian encoding.
pub trait Codec: Sized + Copy {
    /// Appends the value.
    fn put(&self, e: &mut Encoder);
    /// Reads one value (`None`: cut short, or not a value of this type).
    fn get(d: &mut Decoder<'_>) -> Option<Self>;
}

/// Appends values to a byte buffer, little-endian.
#[derive(Debug, Default, Clone)]
pub struct Encoder(pub Vec<u8>);

impl Encoder {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends one value.
    #[inline]
    pub fn put<T: Codec>(&mut self, v: T) {
        v.put(self);
    }

    /// Appends every value of a slice (no length).
    pub fn put_all<T: Codec>(&mut self, v: &[T]) {
        v.iter().for_each(|x| x.put(self));
    }

    /// Appends raw bytes (no length).
    pub fn bytes(&mut self, b: &[u8]) {
        self.0.extend_from_slice(b);
    }

    /// Appends a string as its byte length (u64) and its UTF-8 bytes.
    pub fn str(&mut self, s: &str) {
        self.put(s.len() as u64);
        self.bytes(s.as_bytes());
    }

    /// The bytes written.
    pub fn into_bytes(self) -> Vec<u8> {
        self.0
    }
}

/// Reads values written by [`Encoder`] from a byte slice.
#[derive(Debug, Clone)]
pub struct Decoder<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Decoder<'a> {
    /// Reads from the start of `b`.
    pub fn new(b: &'a [u8]) -> Self {
        Self { b, at: 0 }
    }

    /// Bytes read so far.
    pub fn position(&self) -> usize {
        self.at
    }

    /// Whether every byte has been read.
    pub fn done(&self) -> bool {
        self.at >= self.b.len()
    }

    /// The next `n` raw bytes.
    pub fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.b.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }

    /// The next `N` raw bytes as an array.
    #[inline]
    pub fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        self.take(N)?.try_into().ok()
    }

    /// One value.
    #[inline]
    pub fn get<T: Codec>(&mut self) -> Option<T> {
        T::get(self)
    }

    /// `n` values.
    pub fn get_n<T: Codec>(&mut self, n: usize) -> Option<Vec<T>> {
        (0..n).map(|_| T::get(self)).collect()
    }

    /// A string written by [`Encoder::str`].
    pub fn str(&mut self) -> Option<String> {
        let n = usize::try_from(self.get::<u64>()?).ok()?;
        String::from_utf8(self.take(n)?.to_vec()).ok()
    }
}

macro_rules! le_codec {
    ($($t:ty),*) => {$(
        impl Codec for $t {
            #[inline]
            fn put(&self, e: &mut Encoder) {
                e.0.extend_from_slice(&self.to_le_bytes());
            }
            #[inline]
            fn get(d: &mut Decoder<'_>) -> Option<Self> {
                Some(<$t>::from_le_bytes(d.array()?))
            }
        }
    )*};
}
le_codec!(u8, u32, u64, f64);

impl Codec for Vec3 {
    /// x, y, z as three f64.
    #[inline]
    fn put(&self, e: &mut Encoder) {
        for c in 0..3 {
            self[c].put(e);
        }
    }
    #[inline]
    fn get(d: &mut Decoder<'_>) -> Option<Self> {
        Some(Vec3::new(d.get()?, d.get()?, d.get()?))
    }
}

impl Codec for Kind {
    /// One byte: the kind's code (0 fluid, 1 boundary, 2 piston).
    #[inline]
    fn put(&self, e: &mut Encoder) {
        (*self as u8).put(e);
    }
    #[inline]
    fn get(d: &mut Decoder<'_>) -> Option<Self> {
        match d.get::<u8>()? {
            0 => Some(Kind::Fluid),
            1 => Some(Kind::Boundary),
            2 => Some(Kind::Piston),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every value reads back as written, in order; reads past the end and unknown kinds
    /// answer `None`.
    #[test]
    fn values_round_trip_and_damage_is_refused() {
        let mut e = Encoder::new();
        e.put(7u8);
        e.put(0xdead_beefu32);
        e.put(u64::MAX - 3);
        e.put(-1.5f64);
        e.put(Vec3::new(1.0, -2.0, 3.5));
        e.put_all(&[Kind::Piston, Kind::Fluid]);
        e.str("héllo");
        let b = e.into_bytes();
        assert_eq!(b.len(), 1 + 4 + 8 + 8 + 24 + 2 + 8 + 6);
        assert_eq!(&b[1..5], &0xdead_beefu32.to_le_bytes());
        let mut d = Decoder::new(&b);
        assert_eq!(d.get::<u8>(), Some(7));
        assert_eq!(d.get::<u32>(), Some(0xdead_beef));
        assert_eq!(d.get::<u64>(), Some(u64::MAX - 3));
        assert_eq!(d.get::<f64>(), Some(-1.5));
        assert_eq!(d.get::<Vec3>(), Some(Vec3::new(1.0, -2.0, 3.5)));
        assert_eq!(d.get_n::<Kind>(2), Some(vec![Kind::Piston, Kind::Fluid]));
        assert_eq!(d.str().as_deref(), Some("héllo"));
        assert!(d.done());
        assert_eq!(d.get::<u8>(), None);
        assert_eq!(Decoder::new(&[3]).get::<Kind>(), None);
        assert_eq!(Decoder::new(&[1, 2, 3]).get::<u32>(), None);
    }
}
