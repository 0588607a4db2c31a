//! The halo: copies of the neighbouring ranks' particles within a support of this rank's.

use crate::rank::subdomain::{Read, Wire};
use crate::Solver;

impl Solver {
    /// Keeps, of the whole run's particles (every rank holds them all), those of this rank's
    /// rectangle, then builds the halo. Collective.
    pub(crate) fn localise(&mut self) -> Result<(), String> {
        let pts = self.weighted_points();
        let d = runup_decomp::decompose_points(&pts, self.sub.ranks(), self.sub.radius)
            .map_err(|e| e.to_string())?;
        let me = self.sub.rank();
        let keep: Vec<bool> = self
            .p
            .pos
            .iter()
            .map(|q| d.owner_of(q.x, q.y) == me)
            .collect();
        self.retain_slots(&keep);
        self.sub.decomp = Some(d);
        self.reindex_pistons();
        self.redistribute();
        Ok(())
    }

    /// The horizontal position and balancing weight of every slot (fluid 1, boundary and
    /// piston [`subdomain::SOLID_WEIGHT`]).
    pub(crate) fn weighted_points(&self) -> Vec<([f64; 2], f64)> {
        let w = self.sub.solid_weight;
        (0..self.p.len())
            .map(|i| {
                let q = self.p.pos[i];
                ([q.x, q.y], if self.p.kind[i].is_fluid() { 1.0 } else { w })
            })
            .collect()
    }

    /// Drops the halo copies (the slots then hold only owned particles).
    pub(crate) fn drop_halo(&mut self) {
        if !self.has_halo {
            return;
        }
        let keep = std::mem::take(&mut self.own);
        self.own = keep.clone();
        self.retain_slots(&keep);
        self.has_halo = false;
        self.reindex_pistons();
    }

    /// Exchange 2: the halo copies take their owners' density, predicted velocity and p/ρ²
    /// after the continuity pass, in the packed arrays the momentum pass reads. Collective.
    pub(crate) fn refresh_halo(&mut self) {
        let n = self.sub.ranks();
        if n == 1 {
            return;
        }
        // Slot → index in the packed array of its kind.
        let mut at = vec![0u32; self.p.len()];
        for (k, &i) in self.grid.fluid.order.iter().enumerate() {
            at[i as usize] = k as u32;
        }
        for (k, &i) in self.grid.solid.order.iter().enumerate() {
            at[i as usize] = k as u32;
        }
        let kind = &self.p.kind;
        // δ+-SPH's surface normal sums the neighbours' ∇C: the owners' sums travel too.
        let grad_c = self.sun_shift();
        let (pf, ps, aux) = (
            &mut self.packed_fluid,
            &mut self.packed_solid,
            &mut self.aux,
        );
        let out: Vec<Vec<u8>> = self
            .sub
            .send
            .iter()
            .map(|list| {
                let mut w = Wire::default();
                for &i in list {
                    let i = i as usize;
                    let st = if kind[i].is_fluid() {
                        &pf.state[at[i] as usize]
                    } else {
                        &ps.state[at[i] as usize]
                    };
                    w.put(st.rho);
                    w.put(st.vel);
                    w.put(st.p_over_rho2);
                    if grad_c && kind[i].is_fluid() {
                        w.put(aux[at[i] as usize].grad_c);
                    }
                }
                w.0
            })
            .collect();
        let got = self.sub.exchange(out);
        for (b, list) in got.iter().zip(&self.sub.recv) {
            let mut r = Read::new(b);
            for &i in list {
                let i = i as usize;
                let st = if kind[i].is_fluid() {
                    &mut pf.state[at[i] as usize]
                } else {
                    &mut ps.state[at[i] as usize]
                };
                st.rho = r.next();
                st.vel = r.next();
                st.p_over_rho2 = r.next();
                if grad_c && kind[i].is_fluid() {
                    aux[at[i] as usize].grad_c = r.next();
                }
            }
        }
    }
}
