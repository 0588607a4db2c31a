use super::*;
use runup_state::Vec3;

/// A deterministic xorshift generator in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` particles uniform in [0, 10] × [0, 6] × [0, 2], one in `solid_every` a boundary one.
fn random(n: usize, solid_every: usize, seed: u64) -> Particles {
    let mut r = Rng(seed);
    let mut p = Particles::default();
    for i in 0..n {
        let q = Vec3::new(10.0 * r.next(), 6.0 * r.next(), 2.0 * r.next());
        let kind = if i % solid_every == 0 {
            Kind::Boundary
        } else {
            Kind::Fluid
        };
        p.push(kind, q, Vec3::zeros(), 1000.0, 1.0);
    }
    p
}

#[test]
fn every_particle_is_owned_once_and_lies_in_its_rectangle() {
    let p = random(3000, 4, 7);
    for ranks in [1, 2, 3, 5, 8, 13] {
        let d = decompose(&p, ranks, 0.5).unwrap();
        let rects = d.rects();
        assert_eq!(rects.len(), ranks);
        for (i, q) in p.pos.iter().enumerate() {
            let holding: Vec<usize> = (0..ranks)
                .filter(|&r| rects[r].contains(q.x, q.y))
                .collect();
            assert_eq!(
                holding,
                vec![d.owner[i] as usize],
                "particle {i}, {ranks} ranks"
            );
        }
        let subs = d.census(&p);
        let owned: usize = subs.iter().map(|s| s.fluid + s.solid).sum();
        assert_eq!(owned, p.len());
        assert_eq!(
            subs.iter().map(|s| s.fluid).sum::<usize>(),
            p.count(Kind::Fluid)
        );
    }
}

/// With distinct coordinates each cut is within half a particle of its share, so a leaf's
/// fluid count is within one particle per level of N/R: max − min ≤ ⌈log2 R⌉ + 1.
#[test]
fn balance_is_within_one_particle_per_level_for_distinct_coordinates() {
    let p = random(10_007, 5, 11);
    let nf = p.count(Kind::Fluid);
    for ranks in [2, 3, 6, 7, 16, 64, 100] {
        let subs = decompose(&p, ranks, 0.3).unwrap().census(&p);
        let max = subs.iter().map(|s| s.fluid).max().unwrap();
        let min = subs.iter().map(|s| s.fluid).min().unwrap();
        let levels = (ranks as f64).log2().ceil() as usize;
        assert!(
            max - min <= levels + 1,
            "{ranks} ranks: fluid {min}..{max} of {nf}"
        );
        assert!(imbalance(&subs) < 1.0 + (levels + 1) as f64 * ranks as f64 / nf as f64);
    }
}

/// On a lattice a cut cannot split a column of equal coordinates: the imbalance stays within
/// one lattice plane per cut (a 60 × 40 × 10 block, 4 ranks: planes of 400 or 600).
#[test]
fn lattice_balance_is_within_one_plane_per_cut() {
    let mut p = Particles::default();
    for k in 0..10 {
        for j in 0..40 {
            for i in 0..60 {
                let q = Vec3::new(i as f64, j as f64, k as f64);
                p.push(Kind::Fluid, q, Vec3::zeros(), 1000.0, 1.0);
            }
        }
    }
    let subs = decompose(&p, 4, 2.6).unwrap().census(&p);
    for s in &subs {
        assert_eq!(s.fluid, 6000, "rank {}", s.rank);
    }
    let subs = decompose(&p, 7, 2.6).unwrap().census(&p);
    let mean = 24000.0 / 7.0;
    for s in &subs {
        assert!((s.fluid as f64 - mean).abs() <= 2.0 * 600.0, "{:?}", s);
    }
}

/// The census's box halo and needed halo against brute force over every pair.
#[test]
fn halo_counts_match_brute_force() {
    let p = random(1500, 3, 3);
    let support = 0.7;
    for ranks in [1, 2, 5, 9] {
        let d = decompose(&p, ranks, support).unwrap();
        let rects = d.rects();
        let subs = d.census(&p);
        for (r, s) in subs.iter().enumerate() {
            let others = (0..p.len()).filter(|&j| d.owner[j] as usize != r);
            let boxed: Vec<usize> = others
                .filter(|&j| rects[r].distance(p.pos[j].x, p.pos[j].y) <= support)
                .collect();
            let bf = boxed.iter().filter(|&&j| p.kind[j] == Kind::Fluid).count();
            assert_eq!(
                (s.halo_fluid, s.halo_solid),
                (bf, boxed.len() - bf),
                "{ranks} ranks, rank {r}"
            );
            let needed: Vec<usize> = (0..p.len())
                .filter(|&j| d.owner[j] as usize != r)
                .filter(|&j| {
                    (0..p.len()).any(|i| {
                        d.owner[i] as usize == r
                            && (p.kind[i] == Kind::Fluid || p.kind[j] == Kind::Fluid)
                            && (p.pos[i] - p.pos[j]).norm() < support
                    })
                })
                .collect();
            let nf = needed.iter().filter(|&&j| p.kind[j] == Kind::Fluid).count();
            assert_eq!(
                (s.needed_fluid, s.needed_solid),
                (nf, needed.len() - nf),
                "{ranks} ranks, rank {r}"
            );
            assert!(s.needed_fluid <= s.halo_fluid && s.needed_solid <= s.halo_solid);
            if ranks == 1 {
                assert_eq!(s.halo_fluid + s.halo_solid + s.neighbours, 0);
            } else {
                assert!(s.neighbours >= 1 && s.halo_fluid > 0);
            }
            let f = HaloFields::LEAPFROG_F64;
            assert_eq!(s.halo_bytes(&f), 80 * s.halo_fluid + 8 * s.halo_solid);
        }
    }
}

#[test]
fn bad_requests_are_refused() {
    let p = random(10, 2, 5);
    assert_eq!(decompose(&p, 0, 1.0).unwrap_err(), DecompError::NoRanks);
    assert_eq!(
        decompose(&p, 6, 1.0).unwrap_err(),
        DecompError::TooManyRanks { ranks: 6, fluid: 5 }
    );
    assert!(matches!(
        decompose(&p, 2, f64::NAN),
        Err(DecompError::BadSupport(_))
    ));
}

/// One rank: no halo, no communication, efficiency 1. Two ranks by hand: rank 0 owns 10
/// fluid + 2 solid and receives 3 fluid + 1 solid halo particles from 1 neighbour.
#[test]
fn projection_by_hand() {
    let f = HaloFields::LEAPFROG_F64;
    let net = Network {
        name: "test",
        latency_s: 1e-6,
        bandwidth: 1e8,
    };
    let cost = Cost {
        name: "test",
        fluid_s: 1e-6,
        other_s: 1e-7,
    };
    let one = Subdomain {
        fluid: 20,
        solid: 4,
        ..Subdomain::default()
    };
    let p = project(&[one], &cost, &net, &f);
    assert_eq!(p.efficiency, 1.0);
    assert_eq!(p.comm_s, 0.0);
    let half = Subdomain {
        fluid: 10,
        solid: 2,
        halo_fluid: 3,
        halo_solid: 1,
        neighbours: 1,
        ..Subdomain::default()
    };
    let p = project(&[half.clone(), half], &cost, &net, &f);
    let comp = 10e-6 + 1e-7 * 6.0;
    let exch = 2.0 * 1e-6 + (3.0 * 80.0 + 8.0) / 1e8;
    let reduce = 1e-6;
    assert!((p.step_s - (comp + exch + reduce)).abs() < 1e-15);
    assert!((p.overlapped_s - (comp.max(exch) + reduce)).abs() < 1e-15);
    assert!((p.efficiency - (20e-6 + 4e-7) / (2.0 * p.step_s)).abs() < 1e-12);
}

/// Weighted balance: with a dense block of boundary particles on one side, balancing fluid
/// count leaves the rank holding the block with far more work; weighting boundary particles
/// by their cost evens the work (fluid + w · boundary) to within a few particles' weight.
#[test]
fn weighted_bisection_balances_work() {
    let mut p = random(4000, 1_000_000, 21);
    let mut r = Rng(99);
    for _ in 0..20_000 {
        let q = Vec3::new(2.0 * r.next(), 6.0 * r.next(), 2.0 * r.next());
        p.push(Kind::Boundary, q, Vec3::zeros(), 1000.0, 1.0);
    }
    let w = 0.1;
    let work = |subs: &[Subdomain]| -> Vec<f64> {
        subs.iter()
            .map(|s| s.fluid as f64 + w * s.solid as f64)
            .collect()
    };
    let spread = |v: &[f64]| {
        let max = v.iter().copied().fold(0.0, f64::max);
        max * v.len() as f64 / v.iter().sum::<f64>()
    };
    let by_count = work(&decompose(&p, 4, 0.3).unwrap().census(&p));
    let by_work = work(&decompose_weighted(&p, 4, 0.3, w).unwrap().census(&p));
    assert!(spread(&by_count) > 1.3, "{by_count:?}");
    assert!(spread(&by_work) < 1.01, "{by_work:?}");
}
