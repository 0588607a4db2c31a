//! Tests of the lanes' slab schedule: each slab once, odd after even, one colour apart.

use super::*;
use crate::grid::tests::scattered_in as spread;

/// [`Slabs::run`] runs every slab once, and an odd slab only after both its even
/// neighbours have finished (so adjacent slabs, which may write the same places, never
/// overlap and always run even first), on any number of threads. The even slabs take
/// unequal times, so a schedule that waited for one neighbour only would show.
#[test]
fn slabs_run_each_once_odd_ones_after_their_even_neighbours() {
    use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
    let max = Vec3::new(3.0, 2.0, 4.0);
    let pts = spread(5000, Vec3::new(3.0, 2.0, 0.7));
    let mut g = CellGrid::with_reach(Vec3::zeros(), max, 0.1, 1);
    g.build(&pts, |_| true);
    let mut slabs = Slabs::default();
    slabs.plan(&g);
    let n = slabs.count();
    assert!(n >= 8, "too few slabs to test: {n}");
    for threads in [1, 2, 3, 4] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let clock = AtomicUsize::new(0);
        let events = || (0..n).map(|_| AtomicUsize::new(0)).collect::<Vec<_>>();
        let (runs, start, end) = (events(), events(), events());
        pool.install(|| {
            slabs.run(|k| {
                runs[k].fetch_add(1, SeqCst);
                start[k].store(clock.fetch_add(1, SeqCst), SeqCst);
                // Even slabs 0, 4, 8, ... take longest, so their odd neighbours' other
                // neighbour is done first.
                let ms = if k % 4 == 0 { 20 } else { 2 };
                std::thread::sleep(std::time::Duration::from_millis(ms));
                end[k].store(clock.fetch_add(1, SeqCst), SeqCst);
            })
        });
        for k in 0..n {
            assert_eq!(runs[k].load(SeqCst), 1, "slab {k} on {threads} threads");
            if k % 2 == 1 {
                for e in [k - 1, k + 1].into_iter().filter(|&e| e < n) {
                    assert!(
                        end[e].load(SeqCst) < start[k].load(SeqCst),
                        "odd slab {k} started before slab {e} ended ({threads} threads)"
                    );
                }
            }
        }
    }
}

/// What makes the symmetric passes race-free and complete: the slabs cover the axis'
/// layers in order, every slab but the last is 2·reach layers thick at least (so two
/// slabs of one colour are that far apart), and the slabs' cells list each fluid place
/// once, in place order. The axis is the one the fluid spans more layers of.
#[test]
fn slabs_cover_the_fluid_once_and_keep_one_colour_apart() {
    let max = Vec3::new(3.0, 2.0, 4.0);
    for (fluid_size, axis) in [(Vec3::new(3.0, 2.0, 0.7), 1), (Vec3::new(3.0, 0.4, 4.0), 2)] {
        let mut pts = spread(5000, fluid_size);
        pts.extend(spread(3000, max));
        for reach in [1, 2, 3] {
            let mut g = CellGrid::with_reach(Vec3::zeros(), max, 0.3, reach);
            g.build(&pts, |i| i < 5000);
            let mut slabs = Slabs::default();
            slabs.plan(&g);
            assert_eq!(slabs.axis(), axis, "reach {reach}");
            let b = &slabs.bounds;
            assert_eq!(b[0], 0);
            assert_eq!(*b.last().unwrap() as usize, g.dims()[axis]);
            assert!(slabs.count() > 2, "too few slabs to test: {b:?}");
            for k in 0..slabs.count() {
                let thick = (b[k + 1] - b[k]) as usize;
                assert!(thick >= 1);
                if k + 1 < slabs.count() {
                    assert!(thick >= 2 * reach, "slab {k} of {b:?} at reach {reach}");
                }
            }
            let mut seen = vec![0u32; g.fluid.order.len()];
            for k in 0..slabs.count() {
                let mut last = None;
                slabs.for_each_cell(&g, &g.fluid, k, |c, lo, hi| {
                    assert!(lo < hi && last.is_none_or(|l| l <= lo));
                    assert_eq!((g.fluid.start(c), g.fluid.end(c)), (lo, hi));
                    for s in lo..hi {
                        let layer = g.coords(&pts[g.fluid.order[s] as usize])[axis];
                        assert!((b[k] as usize..b[k + 1] as usize).contains(&layer));
                        seen[s] += 1;
                    }
                    last = Some(hi);
                });
            }
            assert!(seen.iter().all(|&n| n == 1), "a place missed or seen twice");
        }
    }
}
