//! Subdomains: a solver that steps the particles one rank owns, plus a halo of copies of
//! other ranks' particles within one kernel support of its rectangle.
//!
//! The single-process run is the one-rank case of the same code ([`SingleRank`]: every
//! particle owned, no halo, every exchange a no-op). With R ranks the horizontal plane is cut
//! into R rectangles by recursive bisection balanced by fluid count (`runup-decomp`), and a
//! leapfrog step runs as
//!
//! 1. drop the halo; kick and drift the owned particles; move the owned paddle particles;
//!    remove escaped fluid;
//! 2. **migrate**: particles that left the rectangle go to the rank that holds them now (after
//!    a rebalance, to any rank);
//! 3. **halo** (exchange 1): every owned particle within the support of another rectangle is
//!    copied there (position, velocity, density, mass);
//! 4. the continuity pass; **refresh** (exchange 2): the halo copies take their owners' new
//!    density and predicted velocity (and, with δ+-SPH's shifting, ∇C, whose neighbour sum
//!    is its surface normal); the momentum pass; the second kick;
//! 5. one all-gather of the step's maxima and sums (dt, lost particles by reason and the
//!    first of them, energy ledger).
//!
//! Every rank keeps its particles in the single-process slot order (boundary and piston
//! before fluid, each by id), halo copies interleaved in that order. The cell grid is the
//! whole domain's, so a particle's cell, the order its neighbours are visited in and hence
//! every floating-point sum are the single-process ones: the particle states are bitwise
//! those of one process whatever the number of ranks (tested). The energy ledger and the
//! damping zones' loss are summed per rank and then over ranks, so they agree to rounding
//! only.
//!
//! Ranks talk through [`Comm`]: one personalised all-to-all of bytes, which MPI provides
//! (`MPI_Alltoallv`, the `mpi` feature of the `runup` binary) and [`ThreadComm`] provides
//! between threads of one process (tests).

use crate::slots::SlotAcc;
use runup_state::codec::{Codec, Decoder};
use runup_state::{Kind, LostParticle, Particles, Vec3};

/// What the ranks of a run exchange: one collective, a personalised all-to-all of bytes.
/// Every rank calls it in the same sequence (the solver's steps are collective).
pub trait Comm: Send {
    /// This rank's number (0..size).
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Sends `out[q]` to rank q (`out.len() == size`; `out[rank]` comes back to this rank) and
    /// returns what every rank sent this one, by rank.
    fn all_to_all(&mut self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
}

/// The one-rank run: every exchange hands the data back.
#[derive(Debug, Default, Clone, Copy)]
pub struct SingleRank;

impl Comm for SingleRank {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_to_all(&mut self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        out
    }
}

/// Ranks as threads of one process, joined by channels (for tests and in-process runs).
pub struct ThreadComm {
    rank: usize,
    tx: Vec<crossbeam_channel::Sender<Vec<u8>>>,
    rx: Vec<crossbeam_channel::Receiver<Vec<u8>>>,
}

impl ThreadComm {
    /// `n` connected ranks: element r is rank r's end (move each to its own thread).
    pub fn group(n: usize) -> Vec<ThreadComm> {
        // chan[from][to]
        let chans: Vec<Vec<_>> = (0..n)
            .map(|_| (0..n).map(|_| crossbeam_channel::unbounded()).collect())
            .collect();
        (0..n)
            .map(|r| ThreadComm {
                rank: r,
                tx: (0..n).map(|q| chans[r][q].0.clone()).collect(),
                rx: (0..n).map(|q| chans[q][r].1.clone()).collect(),
            })
            .collect()
    }
}

impl Comm for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.tx.len()
    }
    fn all_to_all(&mut self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(out.len(), self.size(), "all_to_all: one buffer per rank");
        for (q, b) in out.into_iter().enumerate() {
            if self.tx[q].send(b).is_err() {
                panic!("rank {q} has stopped: the run cannot go on without it");
            }
        }
        (0..self.size())
            .map(|q| {
                self.rx[q]
                    .recv()
                    .unwrap_or_else(|_| panic!("rank {q} has stopped: the run cannot go on"))
            })
            .collect()
    }
}

/// Sends `bytes` from rank 0 to every rank (the others' `bytes` are ignored).
pub fn broadcast(comm: &mut dyn Comm, bytes: Vec<u8>) -> Vec<u8> {
    let n = comm.size();
    let out = if comm.rank() == 0 {
        vec![bytes; n]
    } else {
        vec![Vec::new(); n]
    };
    comm.all_to_all(out).swap_remove(0)
}

/// Every rank's `bytes`, by rank, on every rank.
pub fn all_gather(comm: &mut dyn Comm, bytes: Vec<u8>) -> Vec<Vec<u8>> {
    let n = comm.size();
    comm.all_to_all(vec![bytes; n])
}

/// The encoder of the exchanged records (the one byte codec, [`runup_state::codec`]).
pub(crate) use runup_state::codec::Encoder as Wire;

/// Reader of [`Wire`] bytes: the peer is this same program, so malformed bytes are a bug
/// (a panic), not an error.
pub(crate) struct Read<'a>(Decoder<'a>);

impl<'a> Read<'a> {
    pub fn new(b: &'a [u8]) -> Self {
        Self(Decoder::new(b))
    }
    pub fn done(&self) -> bool {
        self.0.done()
    }
    /// The next value.
    #[inline]
    pub fn next<T: Codec>(&mut self) -> T {
        self.0.get().expect("exchanged record cut short or damaged")
    }
}

/// One particle with everything a rank needs to step it (what migrates).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Record {
    pub id: u32,
    pub kind: Kind,
    pub pos: Vec3,
    pub vel: Vec3,
    pub rho: f64,
    pub pressure: f64,
    pub mass: f64,
    pub acc: Vec3,
    pub drho: f64,
    pub drift: Vec3,
}

/// Bytes of a migrating particle.
pub const MIGRANT_BYTES: usize = 4 + 1 + 24 + 24 + 8 + 8 + 8 + 24 + 8 + 24;
/// Bytes of a halo copy (exchange 1): id, kind, position, velocity, density, pressure, mass.
pub const HALO_BYTES: usize = 4 + 1 + 24 + 24 + 8 + 8 + 8;
/// Bytes of a halo refresh (exchange 2): density, predicted velocity, p/ρ² (and 24 more for
/// a fluid copy's ∇C with `form = "sun"` shifting).
pub const REFRESH_BYTES: usize = 8 + 24 + 8;

impl Record {
    /// Slot `i` of the arrays.
    /// `drift` may be empty (no XSPH or shifting: zero drift).
    pub fn of(p: &Particles, acc: &SlotAcc, drho: &[f64], drift: &[Vec3], i: usize) -> Self {
        Self {
            id: p.id[i],
            kind: p.kind[i],
            pos: p.pos[i],
            vel: p.vel[i],
            rho: p.rho[i],
            pressure: p.pressure[i],
            mass: p.mass[i],
            acc: acc[i],
            drho: drho[i],
            drift: drift.get(i).copied().unwrap_or_else(Vec3::zeros),
        }
    }

    /// The slot order of a rank: boundary and piston before fluid, each by id.
    pub fn key(&self) -> (bool, u32) {
        (self.kind.is_fluid(), self.id)
    }

    pub fn put(&self, w: &mut Wire, full: bool) {
        w.put(self.id);
        w.put(self.kind);
        w.put(self.pos);
        w.put(self.vel);
        w.put(self.rho);
        w.put(self.pressure);
        w.put(self.mass);
        if full {
            w.put(self.acc);
            w.put(self.drho);
            w.put(self.drift);
        }
    }

    pub fn get(r: &mut Read<'_>, full: bool) -> Self {
        let (id, kind, pos, vel) = (r.next(), r.next(), r.next(), r.next());
        let (rho, pressure, mass) = (r.next(), r.next(), r.next());
        let (acc, drho, drift) = if full {
            (r.next(), r.next(), r.next())
        } else {
            (Vec3::zeros(), 0.0, Vec3::zeros())
        };
        Self {
            id,
            kind,
            pos,
            vel,
            rho,
            pressure,
            mass,
            acc,
            drho,
            drift,
        }
    }
}

/// The per-slot arrays a rank steps, rebuilt from records.
#[derive(Debug, Default)]
pub(crate) struct Slots {
    pub p: Particles,
    pub acc: Vec<Vec3>,
    pub drho: Vec<f64>,
    pub drift: Vec<Vec3>,
    pub own: Vec<bool>,
}

impl Slots {
    pub fn with_capacity(n: usize) -> Self {
        let mut s = Self::default();
        for c in s.p.columns_mut() {
            c.reserve_more(n);
        }
        s.acc.reserve(n);
        s.drho.reserve(n);
        s.drift.reserve(n);
        s.own.reserve(n);
        s
    }

    pub fn push(&mut self, r: &Record, own: bool) {
        let p = &mut self.p;
        p.id.push(r.id);
        p.kind.push(r.kind);
        p.pos.push(r.pos);
        p.vel.push(r.vel);
        p.rho.push(r.rho);
        p.pressure.push(r.pressure);
        p.mass.push(r.mass);
        self.acc.push(r.acc);
        self.drho.push(r.drho);
        self.drift.push(r.drift);
        self.own.push(own);
    }
}

/// Counters of a rank's exchanges (for benchmarks and `summary.json`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExchangeStats {
    /// Steps counted.
    pub steps: u64,
    /// Halo copies received, summed over steps.
    pub halo_particles: u64,
    /// Bytes this rank sent to other ranks, summed over steps (migration, halo, refresh and
    /// the step's reduction).
    pub bytes_sent: u64,
    /// Particles that migrated away from this rank.
    pub migrated: u64,
    /// Rebalances (new rectangles) so far.
    pub rebalances: u64,
    /// Seconds in exchanges (including waiting for the slowest rank).
    pub exchange_s: f64,
    /// Fluid particles this rank owned after the last step.
    pub owned_fluid: u64,
    /// Boundary and piston particles this rank owned after the last step.
    pub owned_solid: u64,
}

/// What a boundary particle costs a step against a fluid particle: 0.13 µs (binned, packed,
/// its density pass) against 3.7 µs (docs/effects.md, "Idle boundary particles"). Rectangles balance
/// fluid + this × boundary, so a rank is not handed the dry land behind a shoreline for free.
pub const SOLID_WEIGHT: f64 = 0.13 / 3.7;

impl ExchangeStats {
    /// One line for the log: exchange seconds, owned particles, halo and bytes per step.
    pub fn summary(&self) -> String {
        let per = |x: u64| x as f64 / self.steps.max(1) as f64;
        format!(
            "{:.2} s in exchanges; owns {} fluid and {} boundary particles; {:.0} halo copies \
             and {:.0} bytes sent per step; {} migrated, {} rebalances",
            self.exchange_s,
            self.owned_fluid,
            self.owned_solid,
            per(self.halo_particles),
            per(self.bytes_sent),
            self.migrated,
            self.rebalances
        )
    }
}

/// The subdomain bookkeeping of a solver.
pub(crate) struct Sub {
    pub comm: Box<dyn Comm>,
    /// The rectangles (None with one rank).
    pub decomp: Option<runup_decomp::Decomposition>,
    /// Halo reach: the neighbour radius max(2h, r0) \[m\].
    pub radius: f64,
    /// Per rank: local slots whose refreshed values go there (in the order sent).
    pub send: Vec<Vec<u32>>,
    /// Per rank: local halo slots filled from there (in the order received).
    pub recv: Vec<Vec<u32>>,
    /// Largest over mean owned work that triggers a rebalance.
    pub rebalance_at: f64,
    /// Work of a boundary or piston particle against a fluid particle's, for balancing.
    pub solid_weight: f64,
    /// A rebalance is due at the next redistribution.
    pub rebalance_due: bool,
    /// Rest positions of every paddle particle, by id (sorted).
    pub piston_rest: Vec<(u32, Vec3)>,
    pub stats: ExchangeStats,
}

impl Sub {
    pub fn new(comm: Box<dyn Comm>, radius: f64) -> Self {
        let n = comm.size();
        Self {
            comm,
            decomp: None,
            radius,
            send: vec![Vec::new(); n],
            recv: vec![Vec::new(); n],
            rebalance_at: 1.2,
            solid_weight: SOLID_WEIGHT,
            rebalance_due: false,
            piston_rest: Vec::new(),
            stats: ExchangeStats::default(),
        }
    }

    pub fn ranks(&self) -> usize {
        self.comm.size()
    }

    pub fn rank(&self) -> usize {
        self.comm.rank()
    }

    /// The all-to-all, counted and timed.
    pub fn exchange(&mut self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let t = std::time::Instant::now();
        let me = self.rank();
        self.stats.bytes_sent += out
            .iter()
            .enumerate()
            .filter(|(q, _)| *q != me)
            .map(|(_, b)| b.len() as u64)
            .sum::<u64>();
        let r = self.comm.all_to_all(out);
        self.stats.exchange_s += t.elapsed().as_secs_f64();
        r
    }

    /// Every rank's values `v` (the same number on each), by rank, and the removed particles
    /// every rank recorded (`first`), in rank order: one all-gather. Nothing more is sent for
    /// a rank that removed none.
    pub fn gather_sums(
        &mut self,
        v: &[f64],
        first: &[LostParticle],
    ) -> (Vec<Vec<f64>>, Vec<LostParticle>) {
        if self.ranks() == 1 {
            return (vec![v.to_vec()], first.to_vec());
        }
        let mut w = Wire::default();
        w.put_all(v);
        for p in first {
            p.put(&mut w);
        }
        let n = self.ranks();
        let mut lost = Vec::new();
        let sums = self
            .exchange(vec![w.0; n])
            .iter()
            .map(|b| {
                let mut r = Read::new(b);
                let row = (0..v.len()).map(|_| r.next()).collect();
                while !r.done() {
                    lost.push(LostParticle::get(&mut r.0).expect("exchanged record damaged"));
                }
                row
            })
            .collect();
        (sums, lost)
    }
}

/// Merges key-sorted record streams into slots in key order; returns, for each stream, the
/// new slot of each of its records. The first stream (a rank's owned particles) is long and
/// the others (halo copies) short: they are sorted together, then merged with the first in
/// one pass.
pub(crate) fn merge(streams: &[(&[Record], bool)]) -> (Slots, Vec<Vec<u32>>) {
    let total: usize = streams.iter().map(|(s, _)| s.len()).sum();
    let rec = |k: u32, i: u32| &streams[k as usize].0[i as usize];
    let mut rest: Vec<(u32, u32)> = Vec::new(); // (stream, index), streams 1..
    for (k, (s, _)) in streams.iter().enumerate().skip(1) {
        rest.extend((0..s.len() as u32).map(|i| (k as u32, i)));
    }
    rest.sort_unstable_by_key(|&(k, i)| rec(k, i).key());
    let mut slots = Slots::with_capacity(total);
    let mut at: Vec<Vec<u32>> = streams.iter().map(|(s, _)| vec![0; s.len()]).collect();
    let first = streams.first().map_or(&[][..], |s| s.0);
    let own0 = streams.first().is_some_and(|s| s.1);
    let (mut i, mut j) = (0, 0);
    while i < first.len() || j < rest.len() {
        let take_first = j >= rest.len()
            || (i < first.len() && first[i].key() < rec(rest[j].0, rest[j].1).key());
        let slot = slots.own.len() as u32;
        if take_first {
            slots.push(&first[i], own0);
            at[0][i] = slot;
            i += 1;
        } else {
            let (k, x) = rest[j];
            slots.push(rec(k, x), streams[k as usize].1);
            at[k as usize][x as usize] = slot;
            j += 1;
        }
    }
    (slots, at)
}

/// Merges two key-sorted record lists.
pub(crate) fn merge_sorted(a: Vec<Record>, b: Vec<Record>) -> Vec<Record> {
    if b.is_empty() {
        return a;
    }
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut a, mut b) = (a.into_iter().peekable(), b.into_iter().peekable());
    loop {
        let next = match (a.peek(), b.peek()) {
            (Some(x), Some(y)) => {
                if x.key() < y.key() {
                    a.next()
                } else {
                    b.next()
                }
            }
            (Some(_), None) => a.next(),
            (None, Some(_)) => b.next(),
            (None, None) => break,
        };
        out.extend(next);
    }
    out
}
