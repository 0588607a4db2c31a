//! Fluid particles removed from a run: counted by reason, and the first few as they were.

use crate::codec::{Codec, Decoder, Encoder};
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt;

/// Why a fluid particle was removed. Checked in this order, so a particle with a NaN is
/// counted as non-finite, never as having left the domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum LossReason {
    /// A non-finite position, velocity or density (NaN or ±∞): the run blew up there.
    NonFinite,
    /// Finite, and outside the domain.
    LeftDomain,
    /// Finite and inside the domain, with a density outside `solver.density_range`.
    Density,
}

impl LossReason {
    /// Every reason, in the order of [`Losses::counts`].
    pub const ALL: [LossReason; 3] = [
        LossReason::NonFinite,
        LossReason::LeftDomain,
        LossReason::Density,
    ];

    /// Its name in `summary.json` and checkpoints' readers: `"non_finite"`, `"left_domain"`,
    /// `"density"`.
    pub fn as_str(self) -> &'static str {
        match self {
            LossReason::NonFinite => "non_finite",
            LossReason::LeftDomain => "left_domain",
            LossReason::Density => "density",
        }
    }

    /// What happened, in words.
    pub fn describe(self) -> &'static str {
        match self {
            LossReason::NonFinite => "became non-finite",
            LossReason::LeftDomain => "left the domain",
            LossReason::Density => "left solver.density_range",
        }
    }
}

impl Codec for LossReason {
    /// One byte: 0 non-finite, 1 left the domain, 2 density.
    fn put(&self, e: &mut Encoder) {
        (*self as u8).put(e);
    }
    fn get(d: &mut Decoder<'_>) -> Option<Self> {
        LossReason::ALL.get(d.get::<u8>()? as usize).copied()
    }
}

/// A removed fluid particle as it was when removed.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct LostParticle {
    /// Its id.
    pub id: u32,
    /// Why it was removed.
    pub reason: LossReason,
    /// The step that removed it (0: when the solver was built; during a settling run, that
    /// run's step).
    pub step: u64,
    /// Simulated time of the removal \[s\] (during a settling run, that run's clock).
    pub time: f64,
    /// Whether it was removed during the settling run of `[solver.settle]`, before t = 0.
    pub settling: bool,
    /// Its position \[m\] (a non-finite value is `null` in JSON).
    #[serde(deserialize_with = "nullable_vec")]
    pub position: [f64; 3],
    /// Its velocity [m/s].
    #[serde(deserialize_with = "nullable_vec")]
    pub velocity: [f64; 3],
    /// Its density [kg/m³].
    #[serde(deserialize_with = "nullable")]
    pub density: f64,
}

/// JSON writes a non-finite number as `null`: read it back as NaN.
fn nullable<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn nullable_vec<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    Ok(<[Option<f64>; 3]>::deserialize(d)?.map(|x| x.unwrap_or(f64::NAN)))
}

impl LostParticle {
    fn floats(&self) -> [f64; 8] {
        let (x, v) = (self.position, self.velocity);
        [self.time, x[0], x[1], x[2], v[0], v[1], v[2], self.density]
    }

    /// Appends it to a checkpoint or the ranks' wire.
    pub fn put(&self, e: &mut Encoder) {
        e.put(self.id);
        e.put(self.reason);
        e.put(self.step);
        e.put(self.settling as u8);
        e.put_all(&self.floats());
    }

    /// Reads one written by [`LostParticle::put`].
    pub fn get(d: &mut Decoder<'_>) -> Option<Self> {
        let (id, reason, step) = (d.get()?, d.get()?, d.get()?);
        let settling = match d.get::<u8>()? {
            0 => false,
            1 => true,
            _ => return None,
        };
        let f: Vec<f64> = d.get_n(8)?;
        Some(Self {
            id,
            reason,
            step,
            time: f[0],
            settling,
            position: [f[1], f[2], f[3]],
            velocity: [f[4], f[5], f[6]],
            density: f[7],
        })
    }
}

/// Bitwise equality (a NaN equals the same NaN): what a restart must reproduce.
impl PartialEq for LostParticle {
    fn eq(&self, o: &Self) -> bool {
        (self.id, self.reason, self.step, self.settling) == (o.id, o.reason, o.step, o.settling)
            && self
                .floats()
                .iter()
                .zip(o.floats())
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

impl Eq for LostParticle {}

impl fmt::Display for LostParticle {
    /// `particle 123 left the domain at t = 1.25 s (step 40) at (x, y, z) m, v = (…) m/s,
    /// ρ = … kg/m³`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (x, v) = (self.position, self.velocity);
        write!(
            f,
            "particle {} {} at t = {} s (step {}{}) at ({:.6e}, {:.6e}, {:.6e}) m, v = ({:.4e}, \
             {:.4e}, {:.4e}) m/s, ρ = {:.6e} kg/m³",
            self.id,
            self.reason.describe(),
            self.time,
            self.step,
            if self.settling { ", settling run" } else { "" },
            x[0],
            x[1],
            x[2],
            v[0],
            v[1],
            v[2],
            self.density
        )
    }
}

/// The fluid particles removed so far, by reason, and the first [`Losses::FIRST`] of them.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Losses {
    /// Removed with a non-finite position, velocity or density.
    pub non_finite: u64,
    /// Removed because they left the domain.
    pub left_domain: u64,
    /// Removed because their density left `solver.density_range`.
    pub density: u64,
    /// The first removed, in the order removed (within a step: by slot, i.e. by id).
    pub first: Vec<LostParticle>,
}

impl Losses {
    /// How many removed particles are kept in [`Losses::first`].
    pub const FIRST: usize = 8;

    /// Every particle removed.
    pub fn total(&self) -> u64 {
        self.non_finite + self.left_domain + self.density
    }

    /// The counts by reason, in the order of [`LossReason::ALL`].
    pub fn counts(&self) -> [u64; 3] {
        [self.non_finite, self.left_domain, self.density]
    }

    /// Those removed for `reason`.
    pub fn count(&self, reason: LossReason) -> u64 {
        self.counts()[reason as usize]
    }

    /// Adds counts by reason (in the order of [`LossReason::ALL`]).
    pub fn add(&mut self, counts: [u64; 3]) {
        self.non_finite += counts[0];
        self.left_domain += counts[1];
        self.density += counts[2];
    }

    /// Room left in [`Losses::first`].
    pub fn room(&self) -> usize {
        Self::FIRST.saturating_sub(self.first.len())
    }

    /// Appends removed particles to [`Losses::first`] while there is room.
    pub fn record(&mut self, removed: impl IntoIterator<Item = LostParticle>) {
        let room = self.room();
        self.first.extend(removed.into_iter().take(room));
    }

    /// The counts in words: `"3 left the domain, 1 left solver.density_range, 0 became
    /// non-finite"`.
    pub fn by_reason(&self) -> String {
        [
            LossReason::LeftDomain,
            LossReason::Density,
            LossReason::NonFinite,
        ]
        .map(|r| format!("{} {}", self.count(r), r.describe()))
        .join(", ")
    }

    /// Appends the losses to a checkpoint or the ranks' wire.
    pub fn put(&self, e: &mut Encoder) {
        e.put_all(&self.counts());
        e.put(self.first.len() as u64);
        for p in &self.first {
            p.put(e);
        }
    }

    /// Reads losses written by [`Losses::put`].
    pub fn get(d: &mut Decoder<'_>) -> Option<Self> {
        let mut l = Losses::default();
        l.add([d.get()?, d.get()?, d.get()?]);
        let n: u64 = d.get()?;
        if n > Self::FIRST as u64 {
            return None;
        }
        for _ in 0..n {
            l.first.push(LostParticle::get(d)?);
        }
        Some(l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lost(id: u32, reason: LossReason) -> LostParticle {
        LostParticle {
            id,
            reason,
            step: 7,
            time: 0.25,
            settling: id == 2,
            position: [1.0, f64::NAN, -0.0],
            velocity: [f64::INFINITY, 2.0, 3.0],
            density: 1000.0,
        }
    }

    /// Losses read back bit for bit (NaN included); only the first eight are kept; a count
    /// of records beyond eight or an unknown reason is refused.
    #[test]
    fn losses_round_trip_and_keep_the_first_eight() {
        let mut l = Losses::default();
        l.add([1, 2, 3]);
        l.record((0..12).map(|i| lost(i, LossReason::ALL[i as usize % 3])));
        assert_eq!(l.first.len(), 8);
        assert_eq!((l.total(), l.count(LossReason::Density)), (6, 3));
        let mut e = Encoder::new();
        l.put(&mut e);
        let b = e.into_bytes();
        assert_eq!(Losses::get(&mut Decoder::new(&b)), Some(l.clone()));
        let mut bad = b.clone();
        bad[24] = 9; // the record count
        assert_eq!(Losses::get(&mut Decoder::new(&bad)), None);
        let mut bad = b.clone();
        bad[32 + 4] = 3; // the first record's reason
        assert_eq!(Losses::get(&mut Decoder::new(&bad)), None);
        let json = serde_json::to_string(&l).unwrap();
        let back: Losses = serde_json::from_str(&json).unwrap();
        assert_eq!(back.first[0].position[1].to_bits(), f64::NAN.to_bits());
        assert_eq!(back.counts(), l.counts());
        assert!(l.first[0].to_string().contains("became non-finite"));
        assert_eq!(
            l.by_reason(),
            "2 left the domain, 3 left solver.density_range, 1 became non-finite"
        );
    }
}
