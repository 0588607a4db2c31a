//! A parallel-efficiency projection from a census: per-rank compute from particle counts,
//! communication from halo bytes, neighbour count and a latency–bandwidth network model.

use crate::{HaloFields, Subdomain};

/// A network as seen by one rank: α (latency per message) and β (bandwidth per rank).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Network {
    /// Name for tables.
    pub name: &'static str,
    /// Latency per message \[s\].
    pub latency_s: f64,
    /// Bandwidth available to one rank [B/s].
    pub bandwidth: f64,
}

impl Network {
    /// An InfiniBand HDR-class cluster: α = 2 µs; 200 Gb/s (25 GB/s) per node shared by 16
    /// ranks, so β = 1.5 GB/s per rank. Assumed, not measured.
    pub const INFINIBAND: Network = Network {
        name: "InfiniBand (2 µs, 1.5 GB/s/rank)",
        latency_s: 2e-6,
        bandwidth: 1.5e9,
    };
    /// 10 Gb Ethernet with TCP MPI: α = 30 µs; 1.25 GB/s per node shared by 16 ranks, so
    /// β = 78 MB/s per rank. Assumed, not measured.
    pub const ETHERNET_10G: Network = Network {
        name: "10 GbE (30 µs, 78 MB/s/rank)",
        latency_s: 30e-6,
        bandwidth: 1.25e9 / 16.0,
    };
}

/// Compute cost of one rank (one core) per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// Name for tables.
    pub name: &'static str,
    /// Per owned fluid particle-step \[s\].
    pub fluid_s: f64,
    /// Per owned boundary particle and per halo particle and step (binned and packed with
    /// the cell lists, no pair sums of its own) \[s\].
    pub other_s: f64,
}

impl Cost {
    /// Measured on this project's 2-core machine (docs/effects.md, "Cost of each effect" and
    /// "Idle boundary particles"): 3.7 µs CPU per fluid particle-step (the paper's model),
    /// 0.13 µs per idle boundary particle-step.
    pub const MEASURED: Cost = Cost {
        name: "3.7 µs/fluid-step (measured)",
        fluid_s: 3.7e-6,
        other_s: 0.13e-6,
    };
    /// The performance issue's per-core target, 10⁸ interactions/s at 78 neighbours:
    /// 0.78 µs per fluid particle-step, other particles scaled alike (0.027 µs).
    pub const TARGET: Cost = Cost {
        name: "0.78 µs/fluid-step (target)",
        fluid_s: 0.78e-6,
        other_s: 0.13e-6 * 0.78 / 3.7,
    };
}

/// What one step costs on R ranks against one rank.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// One rank, no halo, no communication \[s\].
    pub serial_s: f64,
    /// The slowest rank's compute \[s\].
    pub compute_s: f64,
    /// The slowest rank's communication: halo exchange plus the dt reduction \[s\].
    pub comm_s: f64,
    /// The slowest rank's step without overlap (compute + communication) \[s\].
    pub step_s: f64,
    /// With the halo exchange hidden behind the interior computation (the reduction is not) \[s\].
    pub overlapped_s: f64,
    /// serial / (R · step).
    pub efficiency: f64,
    /// serial / (R · overlapped step).
    pub efficiency_overlapped: f64,
}

/// Projects a step on the census `subs`: rank r computes
/// `fluid_s·fluid_r + other_s·(solid_r + halo_r)` and communicates
/// `messages·neighbours_r·α + halo_bytes_r/β` for its halo plus `⌈log2 R⌉·α` for the global
/// dt reduction; the step is the slowest rank's.
pub fn project(subs: &[Subdomain], cost: &Cost, net: &Network, f: &HaloFields) -> Projection {
    let r = subs.len().max(1);
    let fluid: usize = subs.iter().map(|s| s.fluid).sum();
    let solid: usize = subs.iter().map(|s| s.solid).sum();
    let serial_s = cost.fluid_s * fluid as f64 + cost.other_s * solid as f64;
    let reduce = if r > 1 {
        (r as f64).log2().ceil() * net.latency_s
    } else {
        0.0
    };
    let (mut compute_s, mut comm_s, mut step_s, mut overlapped_s) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for s in subs {
        let comp = cost.fluid_s * s.fluid as f64
            + cost.other_s * (s.solid + s.halo_fluid + s.halo_solid) as f64;
        let exch = (f.messages * s.neighbours) as f64 * net.latency_s
            + s.halo_bytes(f) as f64 / net.bandwidth;
        compute_s = compute_s.max(comp);
        comm_s = comm_s.max(exch + reduce);
        step_s = step_s.max(comp + exch + reduce);
        overlapped_s = overlapped_s.max(comp.max(exch) + reduce);
    }
    Projection {
        serial_s,
        compute_s,
        comm_s,
        step_s,
        overlapped_s,
        efficiency: serial_s / (r as f64 * step_s),
        efficiency_overlapped: serial_s / (r as f64 * overlapped_s),
    }
}
