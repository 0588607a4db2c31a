//! Tests of the cell grid: pairs, windows and near bits against brute force, stable sorts on any pool; point sets other tests use.

use super::*;

/// `n` points spread over the box [0, 5] × [0, 3] × [0, 2] (a fixed quasi-random set).
fn scattered(n: usize) -> Vec<Vec3> {
    scattered_in(n, Vec3::new(5.0, 3.0, 2.0))
}

/// `n` points spread over the box [0, size] (a fixed quasi-random set).
pub(crate) fn scattered_in(n: usize, size: Vec3) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let t = i as f64;
            Vec3::new(
                (t * 0.618).fract() * size.x,
                (t * 0.414).fract() * size.y,
                (t * 0.732).fract() * size.z,
            )
        })
        .collect()
}

/// Every pair within the radius is found exactly once, as brute force finds them, from
/// the fluid list and the boundary list together.
#[test]
fn finds_all_pairs() {
    let pts = scattered(400);
    let r = 0.7;
    let fluid = |i: usize| i.is_multiple_of(3);
    for reach in [1, 2, 3] {
        check_all_pairs(&pts, r, reach, fluid);
    }
}

/// `near` is set for every cell whose window holds a particle of the list, at each
/// reach, and clear for most cells of a sparse list (so it prunes): a clustered fluid
/// and a thin boundary layer, on a grid whose rows and planes are not whole words.
#[test]
fn near_bits_cover_every_nonempty_window() {
    let max = Vec3::new(7.3, 5.1, 4.7);
    let mut pts = scattered_in(300, Vec3::new(2.0, 1.5, 1.2));
    pts.extend(scattered_in(300, Vec3::new(7.3, 5.1, 0.2)));
    pts.push(Vec3::new(7.29, 5.09, 4.69)); // the last cell
    pts.push(Vec3::zeros()); // the first
    let fluid = |i: usize| i < 300 || i == 600;
    for reach in [1, 2, 3] {
        let mut g = CellGrid::with_reach(Vec3::zeros(), max, 0.9, reach);
        g.build(&pts, fluid);
        let [nx, ny, nz] = g.dims();
        for list in [&g.fluid, &g.solid] {
            let mut clear = 0;
            for c in 0..nx * ny * nz {
                let mut any = false;
                g.for_each_range(list, g.coords_of(c), |_, _| any = true);
                assert!(list.near(c) || !any, "reach {reach}, cell {c}");
                clear += usize::from(!list.near(c));
            }
            assert!(
                clear * 4 > nx * ny * nz,
                "reach {reach}: {clear} cells clear"
            );
        }
    }
}

/// A window holds the ranges `for_each_range` visits for its cell, whether filled afresh
/// or kept from the previous particle's cell, and follows a change of cell.
#[test]
fn window_matches_ranges() {
    let pts: Vec<Vec3> = (0..300)
        .map(|i| {
            let t = i as f64;
            Vec3::new((t * 0.618).fract() * 5.0, (t * 0.414).fract() * 3.0, 1.0)
        })
        .collect();
    let mut g = CellGrid::with_reach(Vec3::zeros(), Vec3::new(5.0, 3.0, 2.0), 0.7, 2);
    g.build(&pts, |i| i % 2 == 0);
    let mut w = Window::default();
    let mut reused = 0;
    for &i in &g.solid.order {
        let c = g.coords(&pts[i as usize]);
        reused += usize::from(w.cell == g.index(c));
        g.window_into(&g.fluid, c, &mut w);
        let mut want = Vec::new();
        g.for_each_range(&g.fluid, c, |lo, hi| want.push((lo as u32, hi as u32)));
        assert_eq!(w.ranges(), &want[..]);
        assert_eq!(w.is_empty(), !g.fluid_near(c));
    }
    assert!(reused > 0, "no two consecutive particles shared a cell");
}

/// A build that keeps the boundary list gives the lists a fresh grid sorts, and it
/// re-sorts exactly when a boundary particle changes cell or the slots change.
#[test]
fn boundary_list_kept_only_while_unchanged() {
    let mut pts = scattered(400);
    let (min, max) = (Vec3::zeros(), Vec3::new(5.0, 3.0, 2.0));
    let mut kept = CellGrid::with_reach(min, max, 0.7, 2);
    let fresh = |pts: &[Vec3], fluid: &(dyn Fn(usize) -> bool + Sync)| {
        let mut g = CellGrid::with_reach(min, max, 0.7, 2);
        g.build(pts, fluid);
        let ends: Vec<usize> = (0..g.ncell()).map(|c| g.solid.end(c)).collect();
        (g.fluid.order, g.solid.order, ends)
    };
    let fluid = |i: usize| i.is_multiple_of(3);
    let mut check = |pts: &[Vec3], fluid: &(dyn Fn(usize) -> bool + Sync), sorts: u64| {
        kept.build(pts, fluid);
        let (f, s, st) = fresh(pts, fluid);
        assert_eq!((&kept.fluid.order, &kept.solid.order), (&f, &s));
        let ends: Vec<usize> = (0..kept.ncell()).map(|c| kept.solid.end(c)).collect();
        assert_eq!(ends, st);
        assert_eq!(kept.solid_sorts(), sorts);
    };
    check(&pts, &fluid, 1);
    // Fluid moves, walls stay: kept.
    for p in pts.iter_mut().step_by(3) {
        p.x = (p.x + 1.3) % 5.0;
    }
    check(&pts, &fluid, 1);
    // A boundary particle moves within its cell: kept; into another cell: sorted again.
    pts[1].x += 1e-9;
    check(&pts, &fluid, 1);
    pts[1].x = (pts[1].x + 2.0) % 5.0;
    check(&pts, &fluid, 2);
    // A slot removed (the slots after it shift): sorted again.
    pts.remove(0);
    let shifted = |i: usize| (i + 1).is_multiple_of(3);
    check(&pts, &shifted, 3);
    // A boundary slot added after the others: sorted again; a fluid one: kept.
    pts.push(Vec3::new(2.5, 1.5, 1.0));
    assert!(!shifted(pts.len() - 1));
    check(&pts, &shifted, 4);
    pts.push(Vec3::new(2.5, 1.5, 1.0));
    pts.push(Vec3::new(2.5, 1.5, 1.0));
    assert!(shifted(pts.len() - 1));
    check(&pts, &|i: usize| shifted(i) || i == pts.len() - 2, 4);
}

/// `build_fixed` gives the lists `build` gives, computing again only the cells of the
/// slots not marked fixed: a moving boundary particle re-sorts the boundary list only
/// when it changes cell, and a change of the slot count makes it check everything.
#[test]
fn fixed_walls_keep_their_cells() {
    let mut pts = scattered(601);
    let (min, max) = (Vec3::zeros(), Vec3::new(5.0, 3.0, 2.0));
    let mut kept = CellGrid::with_reach(min, max, 0.7, 1);
    let fluid = |i: usize| i.is_multiple_of(3);
    // Slots 1, 4, 7, ... are fixed walls; 2, 5, 8, ... move (a piston).
    let fixed = |i: usize| i % 3 == 1;
    let mut check = |pts: &[Vec3], sorts: u64| {
        kept.build_fixed(pts, fluid, fixed);
        let mut g = CellGrid::with_reach(min, max, 0.7, 1);
        g.build(pts, fluid);
        assert_eq!(kept.fluid.order, g.fluid.order);
        assert_eq!(kept.solid.order, g.solid.order);
        let ends = |g: &CellGrid| (0..g.ncell()).map(|c| g.solid.end(c)).collect::<Vec<_>>();
        assert_eq!(ends(&kept), ends(&g));
        assert_eq!(kept.solid_sorts(), sorts);
    };
    check(&pts, 1);
    // Fluid moves: kept.
    for p in pts.iter_mut().step_by(3) {
        p.x = (p.x + 1.3) % 5.0;
    }
    check(&pts, 1);
    // A moving boundary particle within its cell: kept; into another cell: sorted again.
    pts[2].x += 1e-9;
    check(&pts, 1);
    pts[2].x = (pts[2].x + 2.0) % 5.0;
    check(&pts, 2);
    // A fluid slot removed from the end: everything checked again (and kept).
    assert!(fluid(pts.len() - 1));
    pts.pop();
    check(&pts, 2);
    pts.pop();
    pts.pop();
    check(&pts, 3);
}

/// Each list is the stable sort of its slots by cell, and `start(c)` counts the slots
/// in cells below c, on a grid of many segments, with the fluid as the slots' tail (the
/// solver's layout), interleaved, all or none.
#[test]
fn lists_are_stable_sorts_by_cell() {
    let (min, max) = (Vec3::zeros(), Vec3::new(60.0, 40.0, 8.0));
    let pts = scattered_in(3000, max);
    let tail = |i: usize| i >= 1000;
    let every = |i: usize| i % 3 == 1;
    let all = |_: usize| true;
    let none = |_: usize| false;
    let kinds: [&(dyn Fn(usize) -> bool + Sync); 4] = [&tail, &every, &all, &none];
    for fluid in kinds {
        let mut g = CellGrid::with_reach(min, max, 1.0, 2);
        g.build(&pts, fluid);
        assert!(g.ncell() > 1 << 15, "few segments: {} cells", g.ncell());
        assert_stable_sorts(&g, &pts, fluid);
        assert_eq!(g.fluid.shift, SEGMENT_SHIFT);
    }
}

/// The lists of 60,000 slots built in pools of 1, 3 and 8 threads (the zeroing, the
/// per-segment prefix sums and the dilation run in parallel): for each kind of
/// membership they are the stable sorts by cell, and the near bits are the same words on
/// every pool.
#[test]
fn lists_are_the_same_on_any_pool() {
    let (min, max) = (Vec3::zeros(), Vec3::new(30.0, 20.0, 6.0));
    let pts = scattered_in(60_000, max);
    let tail = |i: usize| i >= 21_000;
    let every = |i: usize| i % 7 != 3;
    let all = |_: usize| true;
    let kinds: [&(dyn Fn(usize) -> bool + Sync); 3] = [&tail, &every, &all];
    for fluid in kinds {
        let mut near: Vec<[Vec<u64>; 2]> = Vec::new();
        for threads in [1, 3, 8] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let g = pool.install(|| {
                let mut g = CellGrid::with_reach(min, max, 1.0, 2);
                g.build(&pts, fluid);
                g
            });
            assert_stable_sorts(&g, &pts, fluid);
            near.push([g.fluid.near.clone(), g.solid.near.clone()]);
        }
        assert!(near.windows(2).all(|w| w[0] == w[1]), "near bits differ");
    }
}

/// More particles than a u16 counts in one segment: the segments shrink (to two cells
/// here) and the lists stay exact.
#[test]
fn crowded_segments_shrink() {
    let max = Vec3::new(8.0, 1.0, 1.0);
    // 100,000 points in x < 2: the first two cells of eight, one segment at 64 cells.
    let pts = scattered_in(100_000, Vec3::new(1.999, 1.0, 1.0));
    let every = |i: usize| !i.is_multiple_of(5);
    let mut g = CellGrid::with_reach(Vec3::zeros(), max, 1.0, 1);
    g.build(&pts, every);
    assert_eq!(g.ncell(), 8);
    assert_eq!(g.fluid.order.len(), 80_000);
    assert_eq!(
        g.fluid.shift, 0,
        "40,000 a cell fits, 80,000 a segment does not"
    );
    assert_eq!(g.solid.shift, SEGMENT_SHIFT);
    assert_stable_sorts(&g, &pts, every);
}

/// Each of `g`'s lists is the stable sort by cell of its slots of `pts`, with the cells'
/// ranges counting the slots in the cells below.
fn assert_stable_sorts(g: &CellGrid, pts: &[Vec3], fluid: impl Fn(usize) -> bool) {
    let ncell = g.ncell();
    let cell = |i: usize| g.index(g.coords(&pts[i]));
    for (list, want) in [(&g.fluid, true), (&g.solid, false)] {
        let mut slots: Vec<usize> = (0..pts.len()).filter(|&i| fluid(i) == want).collect();
        slots.sort_by_key(|&i| cell(i));
        let order: Vec<usize> = list.order.iter().map(|&i| i as usize).collect();
        assert_eq!(order, slots);
        let mut below = vec![0usize; ncell + 1];
        for &i in &slots {
            below[cell(i) + 1] += 1;
        }
        for c in 1..=ncell {
            below[c] += below[c - 1];
        }
        for c in 0..ncell {
            assert_eq!(
                (list.start(c), list.end(c)),
                (below[c], below[c + 1]),
                "cell {c}"
            );
        }
    }
}

fn check_all_pairs(
    pts: &[Vec3],
    r: f64,
    reach: usize,
    fluid: impl Fn(usize) -> bool + Copy + Sync,
) {
    let mut g = CellGrid::with_reach(Vec3::zeros(), Vec3::new(5.0, 3.0, 2.0), r, reach);
    g.build(pts, fluid);
    assert_eq!(g.fluid.order.len() + g.solid.order.len(), pts.len());
    for (a, p) in pts.iter().enumerate() {
        let mut found = Vec::new();
        for list in [&g.fluid, &g.solid] {
            g.for_each_range(list, g.coords(p), |lo, hi| {
                for &b in &list.order[lo..hi] {
                    if (pts[b as usize] - p).norm() < r {
                        found.push(b as usize);
                    }
                }
            });
        }
        found.sort_unstable();
        let brute: Vec<usize> = (0..pts.len())
            .filter(|&b| (pts[b] - p).norm() < r)
            .collect();
        assert_eq!(found, brute, "particle {a}, reach {reach}");
        if brute.iter().any(|&b| fluid(b)) {
            assert!(g.fluid_near(g.coords(p)));
        }
    }
}
