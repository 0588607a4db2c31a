//! The piston wave-maker: placing its particles, their accelerations, their slots.

use crate::Solver;
use runup_state::{Kind, Vec3};

impl Solver {
    /// The acceleration of each piston particle (by `piston_slots`) at the time it was last
    /// placed, by central differences of its velocity (zero while settling).
    pub(crate) fn piston_accelerations(&self) -> Vec<Vec3> {
        let n = self.piston_slots.len();
        let Some((normal, m)) = self.wavemaker.as_ref().filter(|_| !self.settling) else {
            return vec![Vec3::zeros(); n];
        };
        let (t, e) = (self.piston_time, 1e-4);
        let (ahead, behind) = (m.pose(t + e, *normal), m.pose((t - e).max(0.0), *normal));
        let span = t + e - (t - e).max(0.0);
        self.piston_base
            .iter()
            .map(|b| (ahead.place(*b).1 - behind.place(*b).1) / span)
            .collect()
    }

    /// Places the paddle particles by the wave-maker's motion law at time `t`, from their
    /// rest positions (one pose a step, applied to each particle).
    pub(crate) fn move_piston(&mut self, t: f64) {
        self.piston_time = t;
        if let Some((n, m)) = &self.wavemaker {
            let pose = m.pose(if self.settling { 0.0 } else { t }, *n);
            for (&i, base) in self.piston_slots.iter().zip(&self.piston_base) {
                (self.p.pos[i], self.p.vel[i]) = pose.place(*base);
                if self.settling {
                    self.p.vel[i] = Vec3::zeros();
                }
            }
        }
    }

    /// The owned paddle particles' slots and rest positions (after the slots changed).
    pub(crate) fn reindex_pistons(&mut self) {
        if self.sub.ranks() == 1 {
            return;
        }
        self.piston_slots.clear();
        self.piston_base.clear();
        for i in 0..self.p.len() {
            if self.p.kind[i] == Kind::Piston && self.own[i] {
                let id = self.p.id[i];
                let k = self
                    .sub
                    .piston_rest
                    .binary_search_by_key(&id, |&(j, _)| j)
                    .expect("every paddle particle has a rest position");
                self.piston_slots.push(i);
                self.piston_base.push(self.sub.piston_rest[k].1);
            }
        }
    }
}
