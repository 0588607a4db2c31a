//! Domain decomposition census: how a scene's particles would split over R MPI ranks.
//!
//! [`decompose`] cuts the horizontal plane into R rectangles by recursive coordinate
//! bisection balanced by **fluid** particle count (not by area: most of a coast is dry land,
//! whose boundary particles do little work), and assigns every particle to the rectangle
//! holding it. [`Decomposition::census`] then counts, per subdomain, its owned fluid and
//! boundary particles and its halo, exactly from the positions:
//!
//! - **halo** (box halo): particles of other subdomains within the kernel support 2h of the
//!   subdomain's rectangle (horizontal distance; a subdomain spans all z). This is what an
//!   exchange by rectangles sends.
//! - **needed halo**: those of them that an owned particle actually reads: within 2h (3D) of
//!   an owned fluid particle, or fluid and within 2h of an owned boundary particle (dynamic
//!   boundaries sum over fluid neighbours). Boundary–boundary pairs do not interact.
//!
//! Halo bytes per step follow the fields the leapfrog step reads of a neighbour
//! ([`HaloFields`]). This crate is a plain library (no MPI): it is the census the MPI solver
//! will be built against, and `runup check SCENE --ranks R` prints it, with the parallel
//! efficiency [`project`]ed from it under a stated compute cost and network model.

mod bisect;
mod halo;
mod projection;

pub use bisect::Rect;
pub use projection::{project, Cost, Network, Projection};
use runup_state::{Kind, Particles};

/// Errors of a decomposition.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DecompError {
    /// R = 0.
    #[error("--ranks must be at least 1")]
    NoRanks,
    /// More ranks than fluid particles.
    #[error("{ranks} ranks for {fluid} fluid particles: every rank needs fluid to own; use at most {fluid} ranks")]
    TooManyRanks {
        /// Ranks asked for.
        ranks: usize,
        /// Fluid particles.
        fluid: usize,
    },
    /// The support radius is not a positive number.
    #[error("kernel support 2h = {0} m: must be a positive number")]
    BadSupport(f64),
}

/// Bytes a halo exchange carries per halo particle and step, by kind.
///
/// The leapfrog step reads, of each neighbour, its position and velocity in the continuity
/// pass, then its updated density (hence pressure, by the EOS) and its velocity predicted
/// half a step ahead in the momentum pass: two exchanges a step. A fluid halo particle sends
/// position + velocity (48 B) before the continuity pass and density + predicted velocity
/// (32 B) before the momentum pass. A boundary or piston halo particle's position and
/// velocity are prescribed (computable by the receiver), so it sends only its density (8 B).
/// Mass, kind and id are static: sent once when a particle enters the halo, not per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HaloFields {
    /// Bytes per fluid halo particle per step.
    pub fluid: usize,
    /// Bytes per boundary or piston halo particle per step.
    pub solid: usize,
    /// Messages a step to each neighbouring rank.
    pub messages: usize,
}

impl HaloFields {
    /// The paper's model with the leapfrog integrator, all in f64: 80 B fluid, 8 B solid, 2
    /// messages a step.
    pub const LEAPFROG_F64: HaloFields = HaloFields {
        fluid: 24 + 24 + 8 + 24,
        solid: 8,
        messages: 2,
    };
}

/// One subdomain's census.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Subdomain {
    /// Rank number (0..R).
    pub rank: usize,
    /// Its rectangle (x, y) \[m\]; outer sides are infinite.
    pub rect: Option<Rect>,
    /// Owned fluid particles.
    pub fluid: usize,
    /// Owned boundary and piston particles.
    pub solid: usize,
    /// Box halo: fluid particles of other subdomains within 2h of the rectangle.
    pub halo_fluid: usize,
    /// Box halo: boundary and piston particles of other subdomains within 2h of it.
    pub halo_solid: usize,
    /// Needed halo, fluid (read by an owned particle).
    pub needed_fluid: usize,
    /// Needed halo, boundary and piston.
    pub needed_solid: usize,
    /// Ranks it receives box-halo particles from.
    pub neighbours: usize,
}

impl Subdomain {
    /// Halo bytes received per step for the box halo under `f`.
    pub fn halo_bytes(&self, f: &HaloFields) -> usize {
        self.halo_fluid * f.fluid + self.halo_solid * f.solid
    }
    /// Halo bytes per step for the needed halo under `f`.
    pub fn needed_bytes(&self, f: &HaloFields) -> usize {
        self.needed_fluid * f.fluid + self.needed_solid * f.solid
    }
}

/// A decomposition of one particle set.
#[derive(Debug, Clone)]
pub struct Decomposition {
    /// Rank owning each particle (by slot).
    pub owner: Vec<u32>,
    /// Kernel support 2h \[m\] the halos are measured with.
    pub support: f64,
    tree: bisect::Node,
}

/// Splits `p` into `ranks` subdomains by recursive bisection of the fluid particles'
/// horizontal positions, cutting across the longer side of each region's fluid bounding box
/// at the gap between distinct coordinates nearest the balanced share. Each cut is exact up
/// to the fluid particles that share one coordinate value on its axis (a lattice column or
/// row), so the imbalance is at most about one lattice plane per cut. `support` is 2h.
pub fn decompose(p: &Particles, ranks: usize, support: f64) -> Result<Decomposition, DecompError> {
    decompose_weighted(p, ranks, support, 0.0)
}

/// As [`decompose`], balancing work instead of fluid count: each fluid particle weighs 1 and
/// each boundary or piston particle `solid_weight` (its cost per step relative to a fluid
/// particle's; 0 gives [`decompose`]).
pub fn decompose_weighted(
    p: &Particles,
    ranks: usize,
    support: f64,
    solid_weight: f64,
) -> Result<Decomposition, DecompError> {
    if ranks == 0 {
        return Err(DecompError::NoRanks);
    }
    if !(support.is_finite() && support > 0.0) {
        return Err(DecompError::BadSupport(support));
    }
    let fluid = p.count(Kind::Fluid);
    if ranks > fluid {
        return Err(DecompError::TooManyRanks { ranks, fluid });
    }
    let tree = bisect::bisect(p, ranks, solid_weight.max(0.0));
    let owner = p.pos.iter().map(|q| tree.owner(q.x, q.y) as u32).collect();
    Ok(Decomposition {
        owner,
        support,
        tree,
    })
}

/// Splits the plane into `ranks` rectangles balancing the summed weight of the horizontal
/// points `pts` ((x, y), weight), as [`decompose_weighted`] does (fluid weighing 1, boundary
/// `solid_weight`), in any order that every caller shares (the cuts depend only on the
/// sorted coordinates). `owner` then lists the owner of each point.
pub fn decompose_points(
    pts: &[([f64; 2], f64)],
    ranks: usize,
    support: f64,
) -> Result<Decomposition, DecompError> {
    if ranks == 0 {
        return Err(DecompError::NoRanks);
    }
    if !(support.is_finite() && support > 0.0) {
        return Err(DecompError::BadSupport(support));
    }
    let fluid = pts.iter().filter(|p| p.1 >= 1.0).count();
    if ranks > fluid {
        return Err(DecompError::TooManyRanks { ranks, fluid });
    }
    let tree = bisect::bisect_points(pts.iter().copied().filter(|p| p.1 > 0.0).collect(), ranks);
    let owner = pts
        .iter()
        .map(|p| tree.owner(p.0[0], p.0[1]) as u32)
        .collect();
    Ok(Decomposition {
        owner,
        support,
        tree,
    })
}

impl Decomposition {
    /// Number of subdomains.
    pub fn ranks(&self) -> usize {
        let mut v = Vec::new();
        self.tree.leaves(&mut v);
        v.len()
    }

    /// The subdomains' rectangles, by rank.
    pub fn rects(&self) -> Vec<Rect> {
        let mut v = Vec::new();
        self.tree.leaves(&mut v);
        v
    }

    /// Ranks whose rectangles lie within 2h of (x, y) (its owner included), in rank order.
    pub fn ranks_near(&self, x: f64, y: f64) -> Vec<usize> {
        let mut v = Vec::new();
        self.ranks_near_into(x, y, &mut v);
        v
    }

    /// As [`Decomposition::ranks_near`], into `out` (cleared first; no allocation once it has
    /// room).
    pub fn ranks_near_into(&self, x: f64, y: f64, out: &mut Vec<usize>) {
        out.clear();
        self.tree.near(x, y, self.support, out);
    }

    /// The rank whose rectangle holds (x, y) (the rectangles tile the whole plane).
    pub fn owner_of(&self, x: f64, y: f64) -> usize {
        self.tree.owner(x, y)
    }

    /// The census of every subdomain (see the crate docs); `p` must be the particles
    /// decomposed.
    pub fn census(&self, p: &Particles) -> Vec<Subdomain> {
        let rects = self.rects();
        let mut subs: Vec<Subdomain> = rects
            .iter()
            .enumerate()
            .map(|(rank, r)| Subdomain {
                rank,
                rect: Some(*r),
                ..Subdomain::default()
            })
            .collect();
        for i in 0..p.len() {
            let s = &mut subs[self.owner[i] as usize];
            if p.kind[i] == Kind::Fluid {
                s.fluid += 1;
            } else {
                s.solid += 1;
            }
        }
        let box_halo = halo::box_halo(self, p);
        let mut links = vec![Vec::<u32>::new(); subs.len()];
        for &(rank, j) in &box_halo {
            let s = &mut subs[rank as usize];
            if p.kind[j as usize] == Kind::Fluid {
                s.halo_fluid += 1;
            } else {
                s.halo_solid += 1;
            }
            links[rank as usize].push(self.owner[j as usize]);
        }
        for (s, l) in subs.iter_mut().zip(links.iter_mut()) {
            l.sort_unstable();
            l.dedup();
            s.neighbours = l.len();
        }
        for (rank, j) in halo::needed_halo(self, p) {
            let s = &mut subs[rank as usize];
            if p.kind[j as usize] == Kind::Fluid {
                s.needed_fluid += 1;
            } else {
                s.needed_solid += 1;
            }
        }
        subs
    }
}

/// Largest over mean owned fluid count (1 = perfect balance).
pub fn imbalance(subs: &[Subdomain]) -> f64 {
    let n: usize = subs.iter().map(|s| s.fluid).sum();
    let max = subs.iter().map(|s| s.fluid).max().unwrap_or(0);
    if n == 0 {
        return 1.0;
    }
    max as f64 * subs.len() as f64 / n as f64
}

#[cfg(test)]
mod tests;
