//! The diagnostics stage as a whole: records, gauges and inundation, each on its own schedule,
//! fed by the same stream of snapshots; and its state as checkpoint sections.

use crate::{Diagnostics, DiagnosticsError, Gauges, Inundation};
use runup_state::{DiagnosticsRecord, GaugeSample, InundationMaps, Snapshot};

/// Name of the checkpoint section holding the schedule and the energy budget's start.
pub const SECTION_DIAGNOSTICS: &str = "diagnostics";
/// Name of the checkpoint section holding the inundation accumulators.
pub const SECTION_INUNDATION: &str = "inundation";

/// Sampling intervals of the stage's products [s].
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
}

/// Records, gauges and inundation on their schedules. A product is due at the first snapshot
/// at or after its next instant (instants are multiples of its interval); records are also
/// written for the last snapshot of a run. Gauges and inundation sample only on schedule, so
/// a run stopped and resumed samples exactly as one that never stopped.
#[derive(Debug, Clone)]
pub struct Stage {
    diagnostics: Diagnostics,
    gauges: Gauges,
    inundation: Option<Inundation>,
    intervals: Intervals,
    /// Next instants of records, gauges, inundation [s].
    next: [f64; 3],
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
            inundation,
            intervals,
            next: [0.0; 3],
        }
    }

    /// Processes one snapshot; `last`: it is the run's final one.
    pub fn process(&mut self, s: &Snapshot, last: bool) -> Outputs {
        let t = s.time;
        let mut out = Outputs::default();
        let due = |next: &mut f64, dt: f64| {
            let due = t >= *next - TOL;
            while *next <= t + TOL {
                *next += dt;
            }
            due
        };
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
        let mut d = Vec::with_capacity(48);
        d.extend_from_slice(b"RUNUPDG1");
        for x in self.next {
            d.extend_from_slice(&x.to_le_bytes());
        }
        let e0 = self.diagnostics.initial_energy().unwrap_or(f64::NAN);
        d.extend_from_slice(&e0.to_le_bytes());
        let mut v = vec![(SECTION_DIAGNOSTICS.to_string(), d)];
        if let Some(inu) = &self.inundation {
            v.push((SECTION_INUNDATION.to_string(), inu.encode()));
        }
        v
    }

    /// Restores the state from a checkpoint's sections. Returns the names of the sections this
    /// stage needs that were missing (their accumulators start afresh); a malformed section is
    /// an error.
    pub fn restore(
        &mut self,
        sections: &[(String, Vec<u8>)],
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
                let f = |i: usize| {
                    f64::from_le_bytes(b[8 + 8 * i..16 + 8 * i].try_into().expect("8 bytes"))
                };
                self.next = [f(0), f(1), f(2)];
                if f(3).is_finite() {
                    self.diagnostics.set_initial_energy(f(3));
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
        Ok(missing)
    }
}
