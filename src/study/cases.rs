//! The reference cases of `runup study`: what each measures in a run and which error metrics
//! it reports against which reference.
//!
//! A case reads its geometry from the prepared scene (so knobs may change it), optionally sets
//! the initial state ([`Probe::initialise`]), names the instants it samples, observes the
//! solver there and turns its samples into metrics with [`runup_diagnostics::metrics`].

use anyhow::{bail, Result};
use runup_scene::Prepared;
use serde::{Deserialize, Serialize};

mod geometry;
mod lobovsky;
mod solitary;
mod tank;

pub use super::probe::Probe;
pub use lobovsky::{lobovsky_folder, Lobovsky};
pub use solitary::Solitary;
pub use tank::{DamBreak, Hydrostatic, Sloshing, KOSHIZUKA_OKA, MARTIN_MOYCE};

use lobovsky::LobovskyProbe;
use solitary::SolitaryProbe;
use tank::{FrontProbe, PressureProbe, SloshProbe};

/// A study's `[reference]`: the case and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "case", rename_all = "snake_case")]
pub enum Reference {
    /// Dam break (a tank with one water column at x = 0, width a, height 2a): surge front
    /// (largest x of any fluid particle) against Martin & Moyce (1952) and Koshizuka & Oka
    /// (1996), relative RMS over their measured instants that the tank can hold.
    DamBreak(DamBreak),
    /// Still water (a tank with one block filling its width): the pressure of every fluid
    /// particle against the exact hydrostatic profile of the Tait fluid, relative L2 over the
    /// sampled instants.
    Hydrostatic(Hydrostatic),
    /// Linear sloshing: the first standing mode of a tank given as an initial velocity field;
    /// period of the fluid's centre of mass from its zero crossings against
    /// ω² = g k tanh(k h).
    Sloshing(Sloshing),
    /// Lobovsky et al. (2014) dam break (H = 0.3 m, W = 0.6 m, tank 1.61 m): water levels at
    /// the four probes and the pressure at sensor 1, RMS against the measurements in
    /// `$RUNUP_REFERENCE_DATA/dam_break/lobovsky_2014/`.
    Lobovsky(Lobovsky),
    /// Solitary wave (Boussinesq profile built column by column in a tank of still water):
    /// celerity from its peak's arrival at five gauges over `distance`, and the height it
    /// keeps at the last, against sqrt(g (h + A)) and A.
    Solitary(Solitary),
    /// Solitary-wave runup on a plane beach (a tank with a floor profile and Goring's piston):
    /// the highest the water's edge climbs, against Synolakis' (1987) non-breaking law.
    Runup(super::runup::Runup),
}

impl Reference {
    /// The metric columns this case reports; the first is the one plotted and fitted.
    pub fn metric_names(&self) -> &'static [&'static str] {
        match self {
            Reference::DamBreak(_) => &["front_rms_mm", "front_rms_ko"],
            Reference::Hydrostatic(_) => &["pressure_l2", "max_speed_rel"],
            Reference::Sloshing(_) => &["period_error", "period_s"],
            Reference::Solitary(_) => &["celerity_error", "height_loss"],
            Reference::Runup(_) => &[
                "runup_error",
                "runup_rd",
                "law_rd",
                "toe_height",
                "runup_error_toe",
            ],
            Reference::Lobovsky(_) => &[
                "level_rms_h1",
                "level_rms_h2",
                "level_rms_h3",
                "level_rms_h4",
                "pressure_rms_s1",
            ],
        }
    }

    /// What each metric is, for the report.
    pub fn about(&self) -> &'static str {
        match self {
            Reference::DamBreak(_) => {
                "front_rms_mm, front_rms_ko: relative RMS of the surge front x/a against Martin & \
                 Moyce (1952, a = 2.25 in) and Koshizuka & Oka (1996), over their measured \
                 instants before the front reaches the far wall"
            }
            Reference::Hydrostatic(_) => {
                "pressure_l2: relative L2 error of the fluid particles' pressure against the exact \
                 hydrostatic profile of the Tait fluid (bed pressure ρ0 g H); max_speed_rel: \
                 largest |v| / sqrt(gH) at the sampled instants"
            }
            Reference::Sloshing(_) => {
                "period_error: |T − T_lin| / T_lin of the first sloshing mode, T from a \
                 least-squares fit of the zero crossings of the fluid's centre of mass, T_lin \
                 from ω² = g k tanh(k h); period_s: T"
            }
            Reference::Solitary(_) => {
                "celerity_error: |c / sqrt(g(h + A)) − 1|, c the least-squares speed of the \
                 peak's arrival at five gauges over the distance; height_loss: 1 − (peak − h)/A \
                 at the last gauge (gauge: top of the fluid column within dp, + dp/2)"
            }
            Reference::Runup(_) => {
                "runup_error: |R/R_law − 1|, R the highest elevation above still water of the \
                 water's edge on the beach (bed under the sheet's last particle in touch with \
                 it), R_law = 2.831 √(cot β) (H/d)^{5/4} d (Synolakis 1987) for the piston's H; \
                 runup_rd, law_rd: R/d and R_law/d; toe_height: the highest surface at the \
                 beach's toe over H; runup_error_toe: |R/R_law − 1| with the H measured at the \
                 toe"
            }
            Reference::Lobovsky(_) => {
                "level_rms_hN: RMS of h/H against Lobovsky et al. (2014) probe HN; \
                 pressure_rms_s1: RMS of p/(ρ0 g H) at sensor 1 (x = 1.6043 m, z = 3 mm), \
                 both over their records up to the end time"
            }
        }
    }

    /// Checks the parameters (not the scene); errors name the key.
    pub fn validate(&self) -> Result<()> {
        match self {
            Reference::DamBreak(_) | Reference::Lobovsky(_) => Ok(()),
            Reference::Runup(r) => r.validate(),
            Reference::Solitary(w) => {
                if !(w.height > 0.0 && w.height <= 0.6) {
                    bail!("reference.height = {}: A/h in (0, 0.6]", w.height);
                }
                if !(w.crest > 0.0 && w.distance > 0.0) {
                    bail!("reference.crest and reference.distance must be positive [m]");
                }
                Ok(())
            }
            Reference::Hydrostatic(h) => {
                if !(h.from >= 0.0 && h.to >= h.from && h.to.is_finite()) {
                    bail!(
                        "reference.from = {}, reference.to = {}: need 0 ≤ from ≤ to",
                        h.from,
                        h.to
                    );
                }
                if h.samples == 0 {
                    bail!("reference.samples = 0: sample at least one instant");
                }
                Ok(())
            }
            Reference::Sloshing(s) => {
                if !(s.amplitude > 0.0 && s.amplitude < 0.5) {
                    bail!(
                        "reference.amplitude = {}: a fraction of the depth in (0, 0.5)",
                        s.amplitude
                    );
                }
                if !(s.periods >= 1.5 && s.periods.is_finite()) {
                    bail!(
                        "reference.periods = {}: at least 1.5 (three zero crossings)",
                        s.periods
                    );
                }
                Ok(())
            }
        }
    }

    /// The probe of one run of the prepared scene; errors say what the scene lacks.
    pub fn probe(&self, p: &Prepared) -> Result<Box<dyn Probe>> {
        match self {
            Reference::DamBreak(_) => Ok(Box::new(FrontProbe::new(p)?)),
            Reference::Hydrostatic(h) => Ok(Box::new(PressureProbe::new(p, h)?)),
            Reference::Sloshing(s) => Ok(Box::new(SloshProbe::new(p, s)?)),
            Reference::Lobovsky(l) => Ok(Box::new(LobovskyProbe::new(p, l)?)),
            Reference::Solitary(w) => Ok(Box::new(SolitaryProbe::new(p, w)?)),
            Reference::Runup(r) => r.probe(p),
        }
    }
}
