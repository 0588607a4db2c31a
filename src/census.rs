//! `runup check SCENE --ranks R[,R...]`: the decomposition census of a scene's generated
//! particles (see `runup-decomp`) and the parallel efficiency projected from it.

use anyhow::Result;
use runup_decomp::{decompose_weighted, imbalance, project, Cost, HaloFields, Network};
use runup_scene::Prepared;

/// Prints, for each rank count and two balancing rules (fluid count; work = fluid + w ×
/// boundary with w = [`Cost::MEASURED`]'s other/fluid cost ratio), the census totals, the halo bytes per step and the
/// projected efficiency under [`Cost::MEASURED`] and [`Cost::TARGET`] on
/// [`Network::INFINIBAND`] and [`Network::ETHERNET_10G`]; and the per-rank table when one
/// rank count of at most 64 is asked for.
pub fn print(p: &Prepared, ranks: &[usize]) -> Result<()> {
    let particles = &p.generated.particles;
    let support = 2.0 * p.derived.h;
    let f = HaloFields::LEAPFROG_F64;
    println!(
        "decomposition census: recursive bisection in x/y balanced by fluid count; halo = \
         particles of other ranks within 2h = {support:.3} m of a rank's rectangle; halo \
         bytes per step = {} B per fluid + {} B per boundary halo particle ({} messages per \
         neighbour per step)",
        f.fluid, f.solid, f.messages
    );
    let w = Cost::MEASURED.other_s / Cost::MEASURED.fluid_s;
    let rules = [
        ("fluid count".to_string(), 0.0),
        (format!("work (fluid + {w:.4} × boundary)"), w),
    ];
    for &r in ranks {
        for (rule, weight) in &rules {
            let t = std::time::Instant::now();
            let d = decompose_weighted(particles, r, support, *weight)?;
            let subs = d.census(particles);
            let census_s = t.elapsed().as_secs_f64();
            let sum = |g: fn(&runup_decomp::Subdomain) -> usize| subs.iter().map(g).sum::<usize>();
            let max =
                |g: fn(&runup_decomp::Subdomain) -> usize| subs.iter().map(g).max().unwrap_or(0);
            let fluid = sum(|s| s.fluid);
            let halo_f = sum(|s| s.halo_fluid);
            let bytes: Vec<usize> = subs.iter().map(|s| s.halo_bytes(&f)).collect();
            let needed: Vec<usize> = subs.iter().map(|s| s.needed_bytes(&f)).collect();
            println!(
                "ranks {r}, balanced by {rule}: fluid per rank {:.0} mean, {} max (imbalance \
             {:.4}); boundary per rank {:.0} mean, {} max; halo fluid {} \
             ({:.2}% of fluid), halo boundary {}; needed halo fluid {}, boundary {}; \
             neighbours max {}; halo bytes per step per rank: mean {:.0}, max {} (needed: \
             mean {:.0}, max {}); all ranks {:.3e} B/step  [census {census_s:.1} s]",
                fluid as f64 / r as f64,
                max(|s| s.fluid),
                imbalance(&subs),
                sum(|s| s.solid) as f64 / r as f64,
                max(|s| s.solid),
                halo_f,
                100.0 * halo_f as f64 / fluid.max(1) as f64,
                sum(|s| s.halo_solid),
                sum(|s| s.needed_fluid),
                sum(|s| s.needed_solid),
                max(|s| s.neighbours),
                bytes.iter().sum::<usize>() as f64 / r as f64,
                bytes.iter().max().unwrap_or(&0),
                needed.iter().sum::<usize>() as f64 / r as f64,
                needed.iter().max().unwrap_or(&0),
                bytes.iter().sum::<usize>() as f64,
            );
            for cost in [Cost::MEASURED, Cost::TARGET] {
                for net in [Network::INFINIBAND, Network::ETHERNET_10G] {
                    let pr = project(&subs, &cost, &net, &f);
                    println!(
                        "  projected, {}, {}: step {:.3e} s (compute {:.3e}, communication \
                     {:.3e}; serial {:.3e}), efficiency {:.1}% ({:.1}% with the exchange \
                     overlapped)",
                        cost.name,
                        net.name,
                        pr.step_s,
                        pr.compute_s,
                        pr.comm_s,
                        pr.serial_s,
                        100.0 * pr.efficiency,
                        100.0 * pr.efficiency_overlapped
                    );
                }
            }
            if ranks.len() == 1 && r <= 64 && *weight == 0.0 {
                println!(
                    "  rank |        x range [m]        |        y range [m]        |  fluid | \
                 boundary | halo fluid | halo bdy | needed fl | needed bdy | nbrs | halo B/step"
                );
                let fmt = |v: f64| {
                    if v.is_finite() {
                        format!("{v:.1}")
                    } else if v > 0.0 {
                        "+inf".into()
                    } else {
                        "-inf".into()
                    }
                };
                for s in &subs {
                    let rect = s.rect.expect("census rectangles");
                    println!(
                        "  {:>4} | {:>11} .. {:<11} | {:>11} .. {:<11} | {:>6} | {:>8} | {:>10} | \
                     {:>8} | {:>9} | {:>10} | {:>4} | {}",
                        s.rank,
                        fmt(rect.min[0]),
                        fmt(rect.max[0]),
                        fmt(rect.min[1]),
                        fmt(rect.max[1]),
                        s.fluid,
                        s.solid,
                        s.halo_fluid,
                        s.halo_solid,
                        s.needed_fluid,
                        s.needed_solid,
                        s.neighbours,
                        s.halo_bytes(&f)
                    );
                }
            }
        }
    }
    println!(
        "(a census and a projection, not a run: measure with `mpirun -np R runup run` (the \
         `mpi` build); see docs/scaling.md, \"Scaling beyond one machine\")"
    );
    Ok(())
}
