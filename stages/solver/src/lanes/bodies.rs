// The bodies of the four lane passes, as macros (see `passes.rs`): included after it by
// `avx512.rs`, `avx.rs` and `portable.rs`, so each lane type gets its own copy, with its
// closures defined inside the functions that enable AVX-512 or AVX2.

/// The body of `continuity` (one per lane type).
macro_rules! continuity_body {
    ($inp:ident, $diff:ident, $out_fluid:ident, $out_solid:ident) => {{
        let (inp, diff, out_fluid, out_solid) = ($inp, $diff, $out_fluid, $out_solid);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let solid_radius2 = solid_radius2::<K, SPH_SOLID>(inp);
        let rho0 = inp.rho0 as f32;
        let nf = fluid.n;
        let fluid_pairs: u64 = (0..nf.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut wf, mut ws) = (Rows::default(), Rows::default());
                let mut pairs = 0u64;
                for s in c * CHUNK..((c + 1) * CHUNK).min(nf) {
                    let cell = fluid.cell_of(s);
                    wf.fill(grid, &grid.fluid, cell, side);
                    ws.fill(grid, &grid.solid, cell, side);
                    let a = A::of(fluid, s);
                    let av = AV::of(&a, rho0);
                    let (mut drho, mut diffused) = (FV::zero(), FV::zero());
                    let mut n = 0u32;
                    scan(&wf, fluid, &a, support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                        let (_, vdotr) = dv_dot(&av, &b, &blk.r);
                        drho = drho + b.m * vdotr * f;
                        if D::ON {
                            let t = diff.termv(&av, &b, &blk.r, blk.r2, f);
                            drho = drho + t;
                            diffused = diffused + t;
                        }
                        n += blk.m.count();
                    });
                    scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                        if SPH_SOLID {
                            let b = B::of(solid, blk.j);
                            let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                            let (_, vdotr) = dv_dot(&av, &b, &blk.r);
                            drho = drho + b.m * vdotr * f;
                        }
                        n += blk.m.count();
                    });
                    let diff_power = if D::ON {
                        f64::from(a.pr) * diffused.sum()
                    } else {
                        0.0
                    };
                    // SAFETY: each fluid place s is in one chunk, visited once.
                    unsafe { out_fluid.continuity(s, drho.sum(), n, diff_power) };
                    pairs += u64::from(n);
                }
                pairs
            })
            .sum();
        if !SPH_SOLID {
            return (fluid_pairs, 0);
        }
        let ns = solid.n;
        let solid_pairs = (0..ns.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut w = Rows::default();
                let mut n = 0u64;
                for s in c * CHUNK..((c + 1) * CHUNK).min(ns) {
                    w.fill(grid, &grid.fluid, solid.cell_of(s), side);
                    if w.n == 0 {
                        // SAFETY: each boundary place s is in one chunk, visited once.
                        unsafe { out_solid.solid(s, 0.0) };
                        continue;
                    }
                    let a = A::of(solid, s);
                    let av = AV::of(&a, rho0);
                    let mut drho = FV::zero();
                    scan(&w, fluid, &a, support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                        let (_, vdotr) = dv_dot(&av, &b, &blk.r);
                        drho = drho + b.m * vdotr * f;
                        n += u64::from(blk.m.count());
                    });
                    // SAFETY: as above.
                    unsafe { out_solid.solid(s, drho.sum()) };
                }
                n
            })
            .sum();
        (fluid_pairs, solid_pairs)
    }};
}

/// The body of `momentum` (one per lane type).
macro_rules! momentum_body {
    ($inp:ident, $model:ident, $visc:ident, $out:ident) => {{
        let (inp, model, visc, out) = ($inp, $model, $visc, $out);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let solid_radius2 = solid_radius2::<K, SPH_SOLID>(inp);
        let rho0 = inp.rho0 as f32;
        let repel = Repel::of(model);
        let eta2 = visc.eta2();
        let nf = fluid.n;
        (0..nf.div_ceil(CHUNK)).into_par_iter().for_each(|c| {
            let (mut wf, mut ws) = (Rows::default(), Rows::default());
            for s in c * CHUNK..((c + 1) * CHUNK).min(nf) {
                let cell = fluid.cell_of(s);
                wf.fill(grid, &grid.fluid, cell, side);
                ws.fill(grid, &grid.solid, cell, side);
                let a = A::of(fluid, s);
                let av = AV::of(&a, rho0);
                let mut acc = [FV::zero(); 3];
                let (mut bpow, mut vpow) = (FV::zero(), FV::zero());
                scan(&wf, fluid, &a, support2, sx, |blk| {
                    let b = B::of(fluid, blk.j);
                    let r = &blk.r;
                    let inv = inverses(blk.r2, FV::splat(eta2));
                    let (c, cv, dv, pv) =
                        sph_terms::<K, V, false>(&k, &visc, &av, &b, &blk, rho0, inv, FV::splat(1.0));
                    for d in 0..3 {
                        acc[d] = acc[d] + r[d] * c;
                        if V::DV {
                            acc[d] = acc[d] + dv[d] * cv;
                        }
                    }
                    vpow = vpow + FV::splat(0.5) * pv;
                });
                scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                    let b = B::of(solid, blk.j);
                    let (pair, pv) = solid_pair::<K, V, SPH_SOLID, REPULSE>(
                        &k, &visc, &av, &b, &blk, rho0, eta2, &repel,
                    );
                    if SPH_SOLID {
                        vpow = vpow + pv;
                    }
                    bpow = bpow + (pair[0] * b.v[0] + pair[1] * b.v[1] + pair[2] * b.v[2]);
                    for d in 0..3 {
                        acc[d] = acc[d] + pair[d];
                    }
                });
                let acc = Vec3::new(acc[0].sum(), acc[1].sum(), acc[2].sum() - model.gravity);
                // SAFETY: each fluid place s is in one chunk, visited once.
                unsafe { out.momentum(s, acc, bpow.sum(), vpow.sum()) };
            }
        });
    }};
}

/// The body of `continuity_sym` (one per lane type): each fluid pair once, from the first
/// of the two in [`Slabs`]' order, b's half added into `out`'s fluid places; each
/// (fluid, boundary) pair once, from the fluid side, the boundary particle's Dρ/Dt added
/// into `out`'s boundary places. The slabs run in parallel in [`Slabs::run`]'s order (two
/// slabs that write the same place never at once, and always the even one first), each
/// slab's places in order: so every sum is taken in one order whatever the thread count.
macro_rules! continuity_sym_body {
    ($inp:ident, $diff:ident, $out:ident) => {{
        let (inp, diff, out) = ($inp, $diff, $out);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let solid_radius2 = solid_radius2::<K, SPH_SOLID>(inp);
        let rho0 = inp.rho0 as f32;
        let slabs = out.slabs;
        let axis = slabs.axis();
        use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
        let counts = (AtomicU64::new(0), AtomicU64::new(0));
        slabs.run(|slab| {
            let (mut wf, mut ws) = (Rows::default(), Rows::default());
            let (mut fluid_pairs, mut solid_pairs) = (0u64, 0u64);
            // Density diffusion's power: V_a Σ to_a (ψ_a − ψ_b) over a's half, ψ = P/ρ.
            let mut diff_power = 0.0f64;
            slabs.for_each_cell(grid, &grid.fluid, slab, |cell, lo, hi| {
                for s in lo..hi {
                    wf.fill(grid, &grid.fluid, cell, side);
                    ws.fill(grid, &grid.solid, cell, side);
                    let a = A::of(fluid, s);
                    let av = AV::of(&a, rho0);
                    let ma = FV::splat(a.m);
                    let ma_rho = FV::splat(a.m / (rho0 + a.dr));
                    let psi_a = av.pr * av.rho;
                    let (mut drho, mut dpow) = (FV::zero(), FV::zero());
                    let (mut nf, mut ns) = (0u32, 0u32);
                    scan_half(&wf, fluid, &a, (s, axis), support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                        let (_, vdotr) = dv_dot(&av, &b, &blk.r);
                        let t = vdotr * f;
                        drho = drho + b.m * t;
                        let mut to_b = ma * t;
                        if D::ON {
                            let (to_a, g) = diff.splitv(&av, &b, &blk.r, blk.r2, f);
                            drho = drho + to_a;
                            to_b = to_b + ma_rho * g;
                            let psi_b = b.pr * (FV::splat(rho0) + b.dr);
                            dpow = dpow + to_a * (psi_a - psi_b);
                        }
                        let n = blk.n.min(L);
                        // SAFETY: the block's places in the row are in this slab's
                        // share (`Slabs`), which no other thread reaches now.
                        unsafe { to_b.add_into(out.fluid_lanes(0, blk.j, n), n) };
                        nf += blk.m.count();
                    });
                    scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                        if SPH_SOLID {
                            let b = B::of(solid, blk.j);
                            let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                            let (_, vdotr) = dv_dot(&av, &b, &blk.r);
                            let t = vdotr * f;
                            drho = drho + b.m * t;
                            let n = blk.n.min(L);
                            // SAFETY: as above.
                            unsafe { (ma * t).add_into(out.solid_lanes(blk.j, n), n) };
                        }
                        ns += blk.m.count();
                    });
                    // SAFETY: each fluid place is in one slab, visited once.
                    unsafe { out.own_drho(s, drho.sum()) };
                    if D::ON {
                        diff_power += f64::from(a.m / (rho0 + a.dr)) * dpow.sum();
                    }
                    fluid_pairs += 2 * u64::from(nf) + u64::from(ns);
                    if SPH_SOLID {
                        solid_pairs += u64::from(ns);
                    }
                }
            });
            // SAFETY: one slab, one entry.
            unsafe { out.powers.at(slab)[2] = diff_power };
            // Integers: the order of the adds does not matter.
            counts.0.fetch_add(fluid_pairs, Relaxed);
            counts.1.fetch_add(solid_pairs, Relaxed);
        });
        (counts.0.into_inner(), counts.1.into_inner())
    }};
}

/// The body of `momentum_sym` (one per lane type): as `continuity_sym_body`, each fluid
/// pair once (b's half of the acceleration added into `out`'s fluid places, the pair's
/// viscous power counted with a); the boundary pairs from the fluid side only, as in
/// `momentum_body`.
macro_rules! momentum_sym_body {
    ($inp:ident, $model:ident, $visc:ident, $out:ident) => {{
        let (inp, model, visc, out) = ($inp, $model, $visc, $out);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let solid_radius2 = solid_radius2::<K, SPH_SOLID>(inp);
        let rho0 = inp.rho0 as f32;
        let repel = Repel::of(model);
        let eta2 = visc.eta2();
        let slabs = out.slabs;
        let axis = slabs.axis();
        slabs.run(|slab| {
            let (mut wf, mut ws) = (Rows::default(), Rows::default());
            let mut powers = [0.0f64; 2];
            slabs.for_each_cell(grid, &grid.fluid, slab, |cell, lo, hi| {
                for s in lo..hi {
                    wf.fill(grid, &grid.fluid, cell, side);
                    ws.fill(grid, &grid.solid, cell, side);
                    let a = A::of(fluid, s);
                    let av = AV::of(&a, rho0);
                    let ma = FV::splat(a.m);
                    let mut acc = [FV::zero(); 3];
                    let (mut bpow, mut vpow) = (FV::zero(), FV::zero());
                    scan_half(&wf, fluid, &a, (s, axis), support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let r = &blk.r;
                        let inv = inverses(blk.r2, FV::splat(eta2));
                        let (c, cv, dv, pv) =
                            sph_terms::<K, V, true>(&k, &visc, &av, &b, &blk, rho0, inv, FV::splat(1.0));
                        let n = blk.n.min(L);
                        for d in 0..3 {
                            let mut t = r[d] * c;
                            if V::DV {
                                t = t + dv[d] * cv;
                            }
                            acc[d] = acc[d] + t * b.m;
                            // SAFETY: as in `continuity_sym_body`.
                            unsafe {
                                (FV::zero() - t * ma).add_into(out.fluid_lanes(d, blk.j, n), n)
                            };
                        }
                        vpow = vpow + pv * b.m;
                    });
                    scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                        let b = B::of(solid, blk.j);
                        let (pair, pv) = solid_pair::<K, V, SPH_SOLID, REPULSE>(
                            &k, &visc, &av, &b, &blk, rho0, eta2, &repel,
                        );
                        if SPH_SOLID {
                            vpow = vpow + pv;
                        }
                        bpow = bpow + (pair[0] * b.v[0] + pair[1] * b.v[1] + pair[2] * b.v[2]);
                        for d in 0..3 {
                            acc[d] = acc[d] + pair[d];
                        }
                    });
                    let acc =
                        Vec3::new(acc[0].sum(), acc[1].sum(), acc[2].sum() - model.gravity);
                    // SAFETY: each fluid place is in one slab, visited once.
                    let m = unsafe { out.own_acc(s, acc) };
                    powers[0] += m * bpow.sum();
                    powers[1] += m * vpow.sum();
                }
            });
            // SAFETY: one slab, one entry (its diffusion power stays the continuity pass's).
            unsafe { out.powers.at(slab)[..2].copy_from_slice(&powers) };
        });
    }};
}

/// The four passes' entry points for a lane type whose intrinsics need `$features`
/// (`$cpu` says what the caller guarantees), for `avx.rs` and `avx512.rs`.
#[allow(unused_macros)]
macro_rules! simd_entry_points {
    ($features:literal, $cpu:literal) => {
        /// The continuity pass (see [`super::continuity`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn continuity<
            K: GradV,
            D: DiffV,
            O: Sink,
            S: SolidSink,
            const SPH_SOLID: bool,
        >(
            inp: &LaneIn<'_, K>,
            diff: D,
            out_fluid: &O,
            out_solid: &S,
        ) -> (u64, u64) {
            continuity_body!(inp, diff, out_fluid, out_solid)
        }

        /// The momentum pass (see [`super::momentum`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn momentum<
            K: GradV,
            V: ViscV,
            O: Sink,
            const SPH_SOLID: bool,
            const REPULSE: bool,
        >(
            inp: &LaneIn<'_, K>,
            model: &PairModel,
            visc: V,
            out: &O,
        ) {
            momentum_body!(inp, model, visc, out)
        }

        /// The symmetric continuity pass (see [`super::continuity_sym`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn continuity_sym<K: GradV, D: DiffV, const SPH_SOLID: bool>(
            inp: &LaneIn<'_, K>,
            diff: D,
            out: &Slots<'_>,
        ) -> (u64, u64) {
            continuity_sym_body!(inp, diff, out)
        }

        /// The symmetric momentum pass (see [`super::momentum_sym`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn momentum_sym<
            K: GradV,
            V: ViscV,
            const SPH_SOLID: bool,
            const REPULSE: bool,
        >(
            inp: &LaneIn<'_, K>,
            model: &PairModel,
            visc: V,
            out: &Slots<'_>,
        ) {
            momentum_sym_body!(inp, model, visc, out)
        }

        /// The extrapolated wall's sums (see [`super::walls`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn walls<K: GradV, H: Fn(usize) -> [f32; 3] + Sync>(
            inp: &LaneIn<'_, K>,
            head: H,
            out: &mut [[f64; 2]],
        ) {
            walls_body!(inp, head, out)
        }
    };
}

/// The body of `walls` (one per lane type): for each boundary place, over its fluid
/// neighbours b, Σ (p_b + ρ_b (g − a_w)·r_wb) W_wb and Σ W_wb (Adami et al. 2012, eq. 27),
/// from the fluid lanes' densities and P/ρ²; both zero where no fluid is near.
macro_rules! walls_body {
    ($inp:ident, $head:ident, $out:ident) => {{
        let (inp, head, out) = ($inp, $head, $out);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let rho0 = FV::splat(inp.rho0 as f32);
        out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
            let mut w = Rows::default();
            for (kk, o) in out.iter_mut().enumerate() {
                let s = c * CHUNK + kk;
                // The grid's cell (one rank keeps no cell per boundary place in the lanes).
                let cell = grid.cell_of_slot(grid.solid.order[s] as usize);
                w.fill(grid, &grid.fluid, cell, side);
                *o = [0.0, 0.0];
                if w.n == 0 {
                    continue;
                }
                let a = A::of(solid, s);
                let hd = head(s);
                let hv = [FV::splat(hd[0]), FV::splat(hd[1]), FV::splat(hd[2])];
                let (mut num, mut den) = (FV::zero(), FV::zero());
                scan(&w, fluid, &a, support2, sx, |blk| {
                    let b = B::of(fluid, blk.j);
                    let r = blk.r2.max(FV::splat(R2_MIN)).sqrt();
                    let wk = blk.m.select(k.wv(r), FV::zero());
                    let rho = rho0 + b.dr;
                    let p = b.pr * rho * rho;
                    let hr = hv[0] * blk.r[0] + hv[1] * blk.r[1] + hv[2] * blk.r[2];
                    num = num + (p + rho * hr) * wk;
                    den = den + wk;
                });
                *o = [num.sum(), den.sum()];
            }
        });
    }};
}
