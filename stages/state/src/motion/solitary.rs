//! Goring's (1978) piston for a first-order solitary wave, and its target wave.

/// Goring's (1978) piston for a first-order solitary wave (Goring, D. G., 1978, "Tsunamis —
/// the propagation of long waves onto a shelf", Rep. KH-R-38, Caltech, §2.3; also Dean &
/// Dalrymple, Water Wave Mechanics, §6).
///
/// The target wave is η(x, t) = H sech²(k(ct − x − x0)), k = sqrt(3H/(4d³)),
/// c = sqrt(g(d + H)). The piston moves with the depth-averaged velocity under the wave:
/// dX/dt = c η(X, t)/(d + η(X, t)). With s = k(ct − X − x0), dX/ds = (H/(kd)) sech² s, so
/// X = (H/(kd))(1 + tanh s) (X → 0 as t → −∞): the full stroke is S = 2H/(kd) = sqrt(16Hd/3).
/// At time t, s solves s + (H/d)(1 + tanh s) = kct + φ0 (Newton's method; the left side
/// increases with slope in [1, 1 + H/d]).
///
/// The motion runs over s ∈ [−s_a, s_a] with sech² s_a = 10⁻³ (η at the paddle is 0.1% of H
/// when it starts and when it stops), i.e. over T = 2(s_a + (H/d) tanh s_a)/(kc) (Goring's
/// T = 2(3.8 + H/d)/(kc) uses 3.8 instead of s_a ≈ 4.15). The reported displacement is
/// X(t) − X(0), so the paddle starts where it was generated; its stroke is
/// (2H/(kd)) tanh s_a = S·tanh s_a, held after T.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solitary {
    /// Wave height H \[m\].
    pub height: f64,
    /// Still-water depth d \[m\].
    pub depth: f64,
    /// Wave number k = sqrt(3H/(4d³)) [1/m].
    pub k: f64,
    /// Celerity c = sqrt(g(d + H)) [m/s].
    pub c: f64,
    /// Half-range s_a of the phase s (sech² s_a = [`Solitary::START_FRACTION`]).
    pub s_a: f64,
    /// φ0: the right-hand side at t = 0.
    phi0: f64,
    /// X at t = 0 in Goring's coordinate \[m\].
    x_start: f64,
}

impl Solitary {
    /// η/H at the paddle when the motion starts and ends.
    pub const START_FRACTION: f64 = 1e-3;

    /// Goring's piston for height `height` in depth `depth` under gravity `g`.
    pub fn new(height: f64, depth: f64, g: f64) -> Self {
        let k = (3.0 * height / (4.0 * depth.powi(3))).sqrt();
        let c = (g * (depth + height)).sqrt();
        let s_a = (1.0 / Self::START_FRACTION.sqrt()).acosh();
        let r = height / depth;
        let phi0 = -s_a + r * (1.0 - s_a.tanh());
        let x_start = height / (k * depth) * (1.0 - s_a.tanh());
        Solitary {
            height,
            depth,
            k,
            c,
            s_a,
            phi0,
            x_start,
        }
    }

    /// Duration T of the motion \[s\].
    pub fn duration(&self) -> f64 {
        2.0 * (self.s_a + self.height / self.depth * self.s_a.tanh()) / (self.k * self.c)
    }

    /// Stroke of the motion, (2H/(kd)) tanh s_a \[m\].
    pub fn stroke(&self) -> f64 {
        2.0 * self.height / (self.k * self.depth) * self.s_a.tanh()
    }

    /// Time at which the crest passes the paddle (s = 0) \[s\].
    pub fn crest_time(&self) -> f64 {
        0.5 * self.duration()
    }

    /// The phase s at time `t` (clamped to the motion's [0, T]).
    pub fn phase(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.duration());
        let r = self.height / self.depth;
        let rhs = self.k * self.c * t + self.phi0;
        // The root lies in [rhs − 2r, rhs]; Newton from its middle, bisection as a guard.
        let (mut lo, mut hi) = (rhs - 2.0 * r, rhs);
        let mut s = rhs - r;
        for _ in 0..100 {
            let th = s.tanh();
            let f = s + r * (1.0 + th) - rhs;
            if f > 0.0 {
                hi = s;
            } else {
                lo = s;
            }
            let step = f / (1.0 + r * (1.0 - th * th));
            let mut next = s - step;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - s).abs() <= 1e-15 * (1.0 + s.abs()) {
                return next;
            }
            s = next;
        }
        s
    }

    /// Goring's X at time `t` (X → 0 as t → −∞) \[m\].
    pub fn position(&self, t: f64) -> f64 {
        self.height / (self.k * self.depth) * (1.0 + self.phase(t).tanh())
    }

    /// Displacement from the start, X(t) − X(0) \[m\].
    pub fn displacement(&self, t: f64) -> f64 {
        let s = self.phase(t);
        // (H/(kd))(tanh s + tanh s_a), written to avoid cancelling 1 + tanh s.
        self.height / (self.k * self.depth) * (s.tanh() + self.s_a.tanh())
    }

    /// Piston velocity c η/(d + η) at the paddle [m/s]; 0 outside [0, T].
    pub fn velocity(&self, t: f64) -> f64 {
        if !(0.0..=self.duration()).contains(&t) {
            return 0.0;
        }
        let eta = self.height / self.phase(t).cosh().powi(2);
        self.c * eta / (self.depth + eta)
    }

    /// Where the target wave's crest is at time `t`: its distance from the paddle's rest
    /// position along the stroke \[m\] (it moves at c, and passes the paddle at `crest_time`).
    pub fn crest_position(&self, t: f64) -> f64 {
        self.c * t + self.phi0 / self.k - self.x_start
    }

    /// The target surface elevation η(x, t) \[m\] at distance `x` from the paddle's mean rest
    /// position along the stroke (the generated paddle sits at x = 0 at t = 0).
    pub fn elevation(&self, x: f64, t: f64) -> f64 {
        // s = k(ct − X − x0) with X measured in Goring's coordinate.
        let s = self.k * self.c * t + self.phi0 - self.k * (x + self.x_start);
        self.height / s.cosh().powi(2)
    }
}
