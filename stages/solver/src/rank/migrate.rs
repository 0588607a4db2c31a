//! Migration: redistributing particles between ranks as the flow moves.

use crate::rank::subdomain;
use crate::rank::subdomain::{Read, Record, Wire};
use crate::slots::SlotAcc;
use crate::Solver;

impl Solver {
    /// Rebalances the rectangles if due, sends particles that left this rank's rectangle to
    /// their owners, then copies every owned particle within the support of another
    /// rectangle there (the halo). Collective; the slots must hold only owned particles. One
    /// rank: nothing to do.
    pub(crate) fn redistribute(&mut self) {
        let n = self.sub.ranks();
        if n == 1 {
            return;
        }
        let me = self.sub.rank();
        if self.sub.rebalance_due {
            let mut w = Wire::default();
            for ([x, y], wt) in self.weighted_points() {
                w.put(x);
                w.put(y);
                w.put(wt);
            }
            let all = subdomain::all_gather(&mut *self.sub.comm, w.0);
            let mut pts = Vec::new();
            for b in &all {
                let mut r = Read::new(b);
                while !r.done() {
                    pts.push(([r.next(), r.next()], r.next()));
                }
            }
            if let Ok(d) = runup_decomp::decompose_points(&pts, n, self.sub.radius) {
                self.sub.decomp = Some(d);
                self.sub.stats.rebalances += 1;
            }
            self.sub.rebalance_due = false;
        }
        let d = self
            .sub
            .decomp
            .take()
            .expect("several ranks have rectangles");
        // Migration.
        let mut out = vec![Wire::default(); n];
        let mut stay = vec![true; self.p.len()];
        let mut leaving = 0u64;
        for (i, st) in stay.iter_mut().enumerate() {
            let q = d.owner_of(self.p.pos[i].x, self.p.pos[i].y);
            if q != me {
                Record::of(&self.p, &self.acc, &self.drho, &self.drift, i).put(&mut out[q], true);
                *st = false;
                leaving += 1;
            }
        }
        let got = self.sub.exchange(out.into_iter().map(|w| w.0).collect());
        let mut arrivals = Vec::new();
        for b in &got {
            let mut r = Read::new(b);
            while !r.done() {
                arrivals.push(Record::get(&mut r, true));
            }
        }
        self.sub.stats.migrated += leaving;
        let owned: Vec<Record> = (0..self.p.len())
            .filter(|&i| stay[i])
            .map(|i| Record::of(&self.p, &self.acc, &self.drho, &self.drift, i))
            .collect();
        arrivals.sort_unstable_by_key(Record::key);
        let owned = subdomain::merge_sorted(owned, arrivals);
        // Halo: owned particles within the support of another rectangle.
        let rect = d.rects()[me];
        let reach = self.sub.radius;
        let mut out = vec![Wire::default(); n];
        let mut send: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut near = Vec::new();
        for (k, r) in owned.iter().enumerate() {
            let (x, y) = (r.pos.x, r.pos.y);
            let inner = (x - rect.min[0])
                .min(rect.max[0] - x)
                .min(y - rect.min[1])
                .min(rect.max[1] - y);
            if inner > reach {
                continue;
            }
            d.ranks_near_into(x, y, &mut near);
            for &q in near.iter().filter(|&&q| q != me) {
                r.put(&mut out[q], false);
                send[q].push(k as u32);
            }
        }
        let got = self.sub.exchange(out.into_iter().map(|w| w.0).collect());
        let halos: Vec<Vec<Record>> = got
            .iter()
            .map(|b| {
                let mut r = Read::new(b);
                let mut v = Vec::new();
                while !r.done() {
                    v.push(Record::get(&mut r, false));
                }
                v
            })
            .collect();
        let mut streams: Vec<(&[Record], bool)> = vec![(&owned[..], true)];
        streams.extend(halos.iter().map(|h| (&h[..], false)));
        let (slots, at) = subdomain::merge(&streams);
        self.sub.stats.halo_particles += halos.iter().map(|h| h.len() as u64).sum::<u64>();
        for (q, list) in send.iter_mut().enumerate() {
            for k in list.iter_mut() {
                *k = at[0][*k as usize];
            }
            self.sub.recv[q] = at[1 + q].clone();
        }
        self.sub.send = send;
        self.p = slots.p;
        self.acc = SlotAcc::from_vec(slots.acc, &self.p.kind);
        self.drho = slots.drho;
        if self.drifts() {
            self.drift = slots.drift;
        }
        self.own = slots.own;
        self.has_halo = true;
        self.sub.decomp = Some(d);
        self.reindex_pistons();
    }
}
