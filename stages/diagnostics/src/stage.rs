//! The diagnostics stage as a whole: records, gauges, probes, solids' loads and inundation,
//! each on its own schedule, fed by the same stream of snapshots; and its state as checkpoint
//! sections.

use crate::{Diagnostics, DiagnosticsError, Gauges, Inundation, Loads, Probes};
use runup_state::codec::{Decoder, Encoder};
use runup_state::{
    DiagnosticsRecord, GaugeSample, InundationMaps, LoadSample, ProbeSample, Snapshot,
};

/// Name of the checkpoint section holding the schedule and the energy budget's start.
pub const SECTION_DIAGNOSTICS: &str = "diagnostics";
/// Name of the checkpoint section holding the inundation accumulators.
pub const SECTION_INUNDATION: &str = "inundation";
/// Name of the checkpoint section holding the probes' schedules (`RUNUPPB1`, the count, then
/// each probe's next instant, f64 little-endian).
pub const SECTION_PROBES: &str = "probes";
/// Name of the checkpoint section holding the solids' loads schedule (`RUNUPLD1`, the number
/// of solids, then the next instant, f64 little-endian).
pub const SECTION_LOADS: &str = "loads";

/// Sampling intervals of the stage's products \[s\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intervals {
    /// Diagnostics records.
    pub records: f64,
    /// Gauge samples.
    pub gauges: f64,
    /// Inundation samples.
    pub inundation: f64,
}

impl Intervals {
    /// The interval at which snapshots must arrive so that every product is on time: the
    /// smallest of the three.
    pub fn snapshots(&self) -> f64 {
        self.records.min(self.gauges).min(self.inundation)
    }
}

/// What one snapshot produced.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// A diagnostics record, when one was due.
    pub record: Option<DiagnosticsRecord>,
    /// A gauge sample, when one was due (and the scene has gauges).
    pub gauges: Option<GaugeSample>,
    /// One sample per probe that was due, in scene order.
    pub probes: Vec<ProbeSample>,
    /// One sample per solid when the loads were due, in scene order.
    pub loads: Vec<LoadSample>,
}

/// Records, gauges and inundation on their schedules. A product is due at the first snapshot
/// at or after its next instant (instants are multiples of its interval); records are also
/// written for the last snapshot of a run. Gauges, probes (each on its own interval), the
/// solids' loads and inundation sample only on schedule, so a run stopped and resumed samples
/// exactly as one that never stopped.
#[derive(Debug, Clone)]
pub struct Stage {
    diagnostics: Diagnostics,
    gauges: Gauges,
    probes: Probes,
    inundation: Option<Inundation>,
    intervals: Intervals,
    /// Next instants of records, gauges, inundation \[s\].
    next: [f64; 3],
    /// Next instant of each probe \[s\].
    probe_next: Vec<f64>,
    loads: Loads,
    /// Next instant of the loads \[s\].
    loads_next: f64,
}

const TOL: f64 = 1e-12;

impl Stage {
    /// The stage from its parts; schedules start at t = 0.
    pub fn new(
        diagnostics: Diagnostics,
        gauges: Gauges,
        inundation: Option<Inundation>,
        intervals: Intervals,
    ) -> Self {
        Self {
            diagnostics,
            gauges,
            probes: Probes::none(),
            inundation,
            intervals,
            next: [0.0; 3],
            probe_next: Vec::new(),
            loads: Loads::none(),
            loads_next: 0.0,
        }
    }

    /// The stage with these probes (their schedules start at t = 0).
    pub fn with_probes(mut self, probes: Probes) -> Self {
        self.probe_next = vec![0.0; probes.probes().len()];
        self.probes = probes;
        self
    }

    /// The stage with the loads on these solids (their schedule starts at t = 0).
    pub fn with_loads(mut self, loads: Loads) -> Self {
        self.loads = loads;
        self.loads_next = 0.0;
        self
    }

    /// The interval at which snapshots must arrive so that every product, the probes and
    /// loads included, is on time \[s\].
    pub fn snapshot_interval(&self) -> f64 {
        self.intervals
            .snapshots()
            .min(self.probes.min_interval())
            .min(self.loads.interval())
    }

    /// The solids whose loads are sampled.
    pub fn loads(&self) -> &Loads {
        &self.loads
    }

    /// The placed probes.
    pub fn probes(&self) -> &Probes {
        &self.probes
    }

    /// Processes one snapshot; `last`: it is the run's final one.
    pub fn process(&mut self, s: &Snapshot, last: bool) -> Outputs {
        let t = s.time;
        let mut out = Outputs::default();
        let due = |next: &mut f64, dt: f64| due_at(t, next, dt);
        if due(&mut self.next[0], self.intervals.records) || last {
            out.record = Some(self.diagnostics.record(s));
        }
        if due(&mut self.next[1], self.intervals.gauges) && !self.gauges.is_empty() {
            out.gauges = Some(self.gauges.sample(s));
        }
        if due(&mut self.next[2], self.intervals.inundation) {
            if let Some(inu) = &mut self.inundation {
                inu.sample(s);
            }
        }
        let which: Vec<usize> = (0..self.probe_next.len())
            .filter(|&i| due(&mut self.probe_next[i], self.probes.probes()[i].interval))
            .collect();
        if !which.is_empty() {
            out.probes = self.probes.sample(s, &which);
        }
        if !self.loads.is_empty() && due(&mut self.loads_next, self.loads.interval()) {
            out.loads = self.loads.sample(s);
        }
        out
    }

    /// The placed gauges.
    pub fn gauges(&self) -> &Gauges {
        &self.gauges
    }

    /// The inundation maps as of the last sample, if the scene computes them.
    pub fn inundation_maps(&self) -> Option<InundationMaps> {
        self.inundation.as_ref().map(Inundation::maps)
    }

    /// The stage's state as named checkpoint sections.
    pub fn sections(&self) -> Vec<(String, Vec<u8>)> {
        let mut d = Encoder(Vec::with_capacity(48));
        d.bytes(b"RUNUPDG1");
        d.put_all(&self.next);
        d.put(self.diagnostics.initial_energy().unwrap_or(f64::NAN));
        let mut v = vec![(SECTION_DIAGNOSTICS.to_string(), d.into_bytes())];
        if let Some(inu) = &self.inundation {
            v.push((SECTION_INUNDATION.to_string(), inu.encode()));
        }
        if !self.probe_next.is_empty() {
            let mut b = Encoder(Vec::with_capacity(16 + 8 * self.probe_next.len()));
            b.bytes(PROBES_MAGIC);
            b.put(self.probe_next.len() as u64);
            b.put_all(&self.probe_next);
            v.push((SECTION_PROBES.to_string(), b.into_bytes()));
        }
        if !self.loads.is_empty() {
            let mut b = Encoder(Vec::with_capacity(24));
            b.bytes(LOADS_MAGIC);
            b.put(self.loads.solids().len() as u64);
            b.put(self.loads_next);
            v.push((SECTION_LOADS.to_string(), b.into_bytes()));
        }
        v
    }

    /// Restores the state from the sections of a checkpoint taken at `time`. Returns the
    /// names of the sections this stage needs that were missing (their accumulators start
    /// afresh; probes and loads missing from an older checkpoint resume their schedules at the
    /// first instant after `time`); a malformed section is an error.
    pub fn restore(
        &mut self,
        sections: &[(String, Vec<u8>)],
        time: f64,
    ) -> Result<Vec<&'static str>, DiagnosticsError> {
        let find = |name: &str| sections.iter().find(|(n, _)| n == name).map(|(_, b)| b);
        let mut missing = Vec::new();
        match find(SECTION_DIAGNOSTICS) {
            Some(b) => {
                if b.len() != 40 || &b[..8] != b"RUNUPDG1" {
                    return Err(DiagnosticsError::Section {
                        name: SECTION_DIAGNOSTICS.into(),
                        reason: format!("{} bytes of an unknown format", b.len()),
                    });
                }
                let v: Vec<f64> = Decoder::new(&b[8..]).get_n(4).expect("40 bytes");
                self.next = [v[0], v[1], v[2]];
                if v[3].is_finite() {
                    self.diagnostics.set_initial_energy(v[3]);
                }
            }
            None => missing.push(SECTION_DIAGNOSTICS),
        }
        if let Some(inu) = &mut self.inundation {
            match find(SECTION_INUNDATION) {
                Some(b) => inu.decode(b)?,
                None => missing.push(SECTION_INUNDATION),
            }
        }
        if !self.probe_next.is_empty() {
            match find(SECTION_PROBES) {
                Some(b) => self.probe_next = decode_probes(b, self.probe_next.len())?,
                None => {
                    missing.push(SECTION_PROBES);
                    for (i, next) in self.probe_next.iter_mut().enumerate() {
                        *next = 0.0;
                        due_at(time, next, self.probes.probes()[i].interval);
                    }
                }
            }
        }
        if !self.loads.is_empty() {
            match find(SECTION_LOADS) {
                Some(b) => self.loads_next = decode_loads(b, self.loads.solids().len())?,
                None => {
                    missing.push(SECTION_LOADS);
                    self.loads_next = 0.0;
                    due_at(time, &mut self.loads_next, self.loads.interval());
                }
            }
        }
        Ok(missing)
    }
}

const LOADS_MAGIC: &[u8; 8] = b"RUNUPLD1";

/// The loads' next instant from a [`SECTION_LOADS`] section written for `count` solids.
fn decode_loads(b: &[u8], count: usize) -> Result<f64, DiagnosticsError> {
    let bad = |reason: String| DiagnosticsError::Section {
        name: SECTION_LOADS.into(),
        reason,
    };
    if b.len() != 24 || &b[..8] != LOADS_MAGIC {
        return Err(bad(format!("{} bytes of an unknown format", b.len())));
    }
    let mut r = Decoder::new(&b[8..]);
    let n: u64 = r.get().expect("8 bytes");
    if n != count as u64 {
        return Err(bad(format!(
            "holds the loads schedule of {n} solids; this scene has {count} solids"
        )));
    }
    Ok(r.get().expect("8 bytes"))
}

const PROBES_MAGIC: &[u8; 8] = b"RUNUPPB1";

/// The probes' next instants from a [`SECTION_PROBES`] section written for `count` probes.
fn decode_probes(b: &[u8], count: usize) -> Result<Vec<f64>, DiagnosticsError> {
    let bad = |reason: String| DiagnosticsError::Section {
        name: SECTION_PROBES.into(),
        reason,
    };
    if b.len() < 16 || &b[..8] != PROBES_MAGIC {
        return Err(bad(format!("{} bytes of an unknown format", b.len())));
    }
    let mut r = Decoder::new(&b[8..]);
    let n: u64 = r.get().expect("8 bytes");
    if n != count as u64 || b.len() != 16 + 8 * count {
        return Err(bad(format!(
            "holds {n} probes' schedules in {} bytes; this scene has {count} probes",
            b.len()
        )));
    }
    Ok(r.get_n(count).expect("checked length"))
}

/// Whether a product whose next instant is `next` is due at time `t`; advances `next` past
/// `t` by steps of `dt`.
fn due_at(t: f64, next: &mut f64, dt: f64) -> bool {
    let due = t >= *next - TOL;
    while *next <= t + TOL {
        *next += dt;
    }
    due
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Frame, GaugeConfig};
    use runup_dem::Dem;
    use runup_sph::Tait;
    use runup_state::{DtLimit, Kind, Particles, Vec3};

    fn snap(time: f64) -> Snapshot {
        let mut p = Particles::default();
        for i in 0..4 {
            let q = Vec3::new(i as f64 + 0.5, 0.5, 0.5);
            p.push(Kind::Fluid, q, Vec3::zeros(), 1000.0, 1000.0);
        }
        Snapshot {
            step: 0,
            time,
            dt: 0.05,
            dt_limit: DtLimit::Cap,
            lost: 0,
            piston_displacement: 0.0,
            piston_velocity: 0.0,
            energy: Default::default(),
            particles: p.into(),
        }
    }

    fn stage() -> Stage {
        let eos = Tait::new(1000.0, 7.0, 10.0);
        let d = Diagnostics::new(&snap(0.0).particles, 9.81, eos, 0.1);
        let g = GaugeConfig {
            name: "g".into(),
            xy: [1.0, 0.5],
            frame: Frame::Local,
        };
        let gauges = Gauges::new(&[g], None, 1.3, 1.0).unwrap();
        let dem = Dem::from_fn(4, 1, 1.0, |_, _| 0.0);
        let inu = Inundation::new(&dem, -1.0, 1.0, 1.3, 0.5);
        let iv = Intervals {
            records: 0.5,
            gauges: 0.25,
            inundation: 1.0,
        };
        assert_eq!(iv.snapshots(), 0.25);
        Stage::new(d, gauges, Some(inu), iv)
    }

    #[test]
    fn each_product_keeps_its_schedule_and_resumes_it() {
        let mut s = stage();
        let mut got = Vec::new();
        // Snapshots at the first steps at or after every 0.25 s (steps of 0.1 s).
        for t in [0.0, 0.3, 0.5, 0.8, 1.0, 1.3] {
            let o = s.process(&snap(t), false);
            got.push((t, o.record.is_some(), o.gauges.is_some()));
        }
        assert_eq!(
            got,
            [
                (0.0, true, true),
                (0.3, false, true),
                (0.5, true, true),
                (0.8, false, true), // gauges: 0.75 s was passed, due once
                (1.0, true, true),
                (1.3, false, true),
            ]
        );
        assert!(
            s.process(&snap(1.35), true).record.is_some(),
            "the last snapshot"
        );
        assert_eq!(s.inundation.as_ref().unwrap().samples(), 2); // 0 and 1 s
                                                                 // A restored stage continues the schedules and accumulators.
        let mut r = stage();
        assert!(r.restore(&s.sections(), 1.35).unwrap().is_empty());
        assert_eq!(r.next, s.next);
        assert_eq!(
            r.diagnostics.initial_energy(),
            s.diagnostics.initial_energy()
        );
        assert_eq!(r.inundation.as_ref().unwrap().samples(), 2);
        let mut fresh = stage();
        assert_eq!(
            fresh.restore(&[], 0.0).unwrap(),
            [SECTION_DIAGNOSTICS, SECTION_INUNDATION]
        );
        let bad = vec![(SECTION_DIAGNOSTICS.to_string(), vec![1, 2, 3])];
        assert!(fresh.restore(&bad, 0.0).is_err());
    }

    /// Each probe samples on its own interval; a restored stage continues the probes'
    /// schedules exactly; a checkpoint without the probes' section (older runs) resumes them
    /// at the first instant after its time; a section for another number of probes is refused.
    #[test]
    fn probes_keep_their_own_schedules_across_a_restore() {
        let probe = |name: &str, interval: f64| crate::ProbeConfig {
            name: name.into(),
            quantity: crate::ProbeQuantity::Pressure,
            point: Some([1.0, 0.5, 0.5]),
            start: None,
            end: None,
            count: None,
            interval: Some(interval),
            frame: Frame::Local,
        };
        let cfg = [probe("a", 0.2), probe("b", 0.5)];
        let with =
            |s: Stage| s.with_probes(Probes::new(&cfg, 0.25, None, 1.3, 1.0, 9.81, 3).unwrap());
        let mut s = with(stage());
        assert_eq!(s.snapshot_interval(), 0.2);
        let times = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1];
        let mut seen = Vec::new();
        let mut restored = None;
        for (n, &t) in times.iter().enumerate() {
            let o = s.process(&snap(t), false);
            seen.extend(o.probes.iter().map(|p| (p.name.clone(), t)));
            assert!(o.probes.iter().all(|p| p.values[0].is_finite()));
            if n == 5 {
                let mut r = with(stage());
                assert!(r.restore(&s.sections(), t).unwrap().is_empty());
                let mut old = with(stage());
                let no_probes: Vec<_> = s
                    .sections()
                    .into_iter()
                    .filter(|(n, _)| n != SECTION_PROBES)
                    .collect();
                assert_eq!(old.restore(&no_probes, t).unwrap(), [SECTION_PROBES]);
                assert_eq!(old.probe_next, r.probe_next, "rebuilt from the time");
                restored = Some(r);
            }
        }
        let at =
            |name: &str| -> Vec<f64> { seen.iter().filter(|p| p.0 == name).map(|p| p.1).collect() };
        assert_eq!(at("a"), [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(at("b"), [0.0, 0.5, 1.0]);
        let mut r = restored.unwrap();
        let mut again = Vec::new();
        for &t in &times[6..] {
            again.extend(
                r.process(&snap(t), false)
                    .probes
                    .iter()
                    .map(|p| (p.name.clone(), t)),
            );
        }
        let tail: Vec<_> = seen.iter().filter(|p| p.1 > 0.5).cloned().collect();
        assert_eq!(again, tail);
        let mut other =
            stage().with_probes(Probes::new(&cfg[..1], 0.25, None, 1.3, 1.0, 9.81, 3).unwrap());
        let e = other.restore(&s.sections(), 1.1).unwrap_err().to_string();
        assert!(e.contains("probes") && e.contains("1 probes"), "{e}");
    }

    /// The solids' loads sample on their own interval (one sample per solid, in order); a
    /// restored stage continues their schedule exactly; a checkpoint without the `loads`
    /// section (older runs) resumes it at the first instant after its time; a section for
    /// another number of solids, or malformed, is refused; a stage without solids writes no
    /// section and samples nothing.
    #[test]
    fn loads_keep_their_schedule_across_a_restore() {
        use crate::{LoadFace, LoadSolid};
        let face = |z: f64, nz: f64| LoadFace {
            pos: Vec3::new(1.0, 0.5, z),
            normal: Vec3::new(0.0, 0.0, nz),
            area: 0.25,
        };
        let solids = vec![
            LoadSolid::new("a", vec![face(0.5, 1.0)]),
            LoadSolid::new("b", vec![face(0.5, -1.0)]),
        ];
        let loads = |n: usize| Loads::new(solids[..n].to_vec(), 0.3, 1.3, 9.81, 3);
        let mut s = stage().with_loads(loads(2));
        assert_eq!(
            s.snapshot_interval(),
            0.25,
            "the gauges' interval is shorter"
        );
        assert_eq!(
            stage()
                .with_loads(Loads::new(solids.clone(), 0.1, 1.3, 9.81, 3))
                .snapshot_interval(),
            0.1
        );
        let times = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1];
        let mut seen = Vec::new();
        let mut restored = None;
        for (n, &t) in times.iter().enumerate() {
            let o = s.process(&snap(t), false);
            if !o.loads.is_empty() {
                let names: Vec<&str> = o.loads.iter().map(|l| l.name.as_str()).collect();
                assert_eq!(names, ["a", "b"]);
                assert!(o
                    .loads
                    .iter()
                    .all(|l| l.force.iter().all(|f| f.is_finite())));
                seen.push(t);
            }
            if n == 4 {
                let mut r = stage().with_loads(loads(2));
                assert!(r.restore(&s.sections(), t).unwrap().is_empty());
                assert_eq!(r.loads_next, s.loads_next);
                let mut old = stage().with_loads(loads(2));
                let no_loads: Vec<_> = s
                    .sections()
                    .into_iter()
                    .filter(|(n, _)| n != SECTION_LOADS)
                    .collect();
                assert_eq!(old.restore(&no_loads, t).unwrap(), [SECTION_LOADS]);
                assert_eq!(old.loads_next, r.loads_next, "rebuilt from the time");
                restored = Some(r);
            }
        }
        assert_eq!(seen, [0.0, 0.3, 0.6, 0.9]);
        let mut r = restored.unwrap();
        let again: Vec<f64> = times[5..]
            .iter()
            .filter(|&&t| !r.process(&snap(t), false).loads.is_empty())
            .copied()
            .collect();
        assert_eq!(again, [0.6, 0.9]);
        let mut other = stage().with_loads(loads(1));
        let e = other.restore(&s.sections(), 1.1).unwrap_err().to_string();
        assert!(e.contains("loads") && e.contains("1 solids"), "{e}");
        let bad = vec![(SECTION_LOADS.to_string(), vec![0u8; 16])];
        assert!(stage().with_loads(loads(2)).restore(&bad, 0.0).is_err());
        let mut none = stage();
        assert!(none.sections().iter().all(|(n, _)| n != SECTION_LOADS));
        assert!(none.process(&snap(0.0), false).loads.is_empty());
    }
}
