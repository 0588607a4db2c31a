//! Recursive coordinate bisection in x and y, balanced by fluid particle count.

use runup_state::{Kind, Particles};

/// A horizontal rectangle [min, max) in x and y (unbounded sides are infinite); subdomains
/// reach over all z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Lower corner (x, y) \[m\].
    pub min: [f64; 2],
    /// Upper corner (x, y) \[m\].
    pub max: [f64; 2],
}

impl Rect {
    /// The whole plane.
    pub const ALL: Rect = Rect {
        min: [f64::NEG_INFINITY; 2],
        max: [f64::INFINITY; 2],
    };

    /// Whether (x, y) lies in [min, max).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.min[0] <= x && x < self.max[0] && self.min[1] <= y && y < self.max[1]
    }

    /// Horizontal distance from (x, y) to the rectangle (0 inside).
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let dx = (self.min[0] - x).max(x - self.max[0]).max(0.0);
        let dy = (self.min[1] - y).max(y - self.max[1]).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }
}

/// A node of the bisection tree: a leaf is one rank's rectangle.
#[derive(Debug, Clone)]
pub(crate) enum Node {
    Leaf {
        rank: usize,
        rect: Rect,
    },
    Split {
        rect: Rect,
        low: Box<Node>,
        high: Box<Node>,
    },
}

impl Node {
    pub(crate) fn rect(&self) -> &Rect {
        match self {
            Node::Leaf { rect, .. } | Node::Split { rect, .. } => rect,
        }
    }

    /// Leaf rectangles in rank order.
    pub(crate) fn leaves(&self, out: &mut Vec<Rect>) {
        match self {
            Node::Leaf { rect, .. } => out.push(*rect),
            Node::Split { low, high, .. } => {
                low.leaves(out);
                high.leaves(out);
            }
        }
    }

    /// The rank whose rectangle holds (x, y).
    pub(crate) fn owner(&self, x: f64, y: f64) -> usize {
        match self {
            Node::Leaf { rank, .. } => *rank,
            Node::Split { low, high, .. } => {
                if low.rect().contains(x, y) {
                    low.owner(x, y)
                } else {
                    high.owner(x, y)
                }
            }
        }
    }

    /// Pushes every rank whose rectangle lies within `reach` of (x, y), in rank order.
    pub(crate) fn near(&self, x: f64, y: f64, reach: f64, out: &mut Vec<usize>) {
        if self.rect().distance(x, y) > reach {
            return;
        }
        match self {
            Node::Leaf { rank, .. } => out.push(*rank),
            Node::Split { low, high, .. } => {
                low.near(x, y, reach, out);
                high.near(x, y, reach, out);
            }
        }
    }
}

/// A point to balance: horizontal position and weight.
type Point = ([f64; 2], f64);

/// Splits `rect` holding the points `pts` among `ranks` ranks (numbered from `first`): the
/// cut runs across the longer horizontal side of the points' bounding box, at the gap
/// between distinct coordinates whose weight below is nearest the share ranks_low/ranks.
fn split(rect: Rect, pts: &mut [Point], ranks: usize, first: usize) -> Node {
    if ranks == 1 {
        return Node::Leaf { rank: first, rect };
    }
    let lo_ranks = ranks / 2;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (p, _) in pts.iter() {
        for c in 0..2 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let axis = usize::from(hi[1] - lo[1] > hi[0] - lo[0]);
    pts.sort_unstable_by(|a, b| a.0[axis].total_cmp(&b.0[axis]));
    let n = pts.len();
    // below[k]: the weight of pts[..k], summed in order.
    let mut below = Vec::with_capacity(n + 1);
    below.push(0.0);
    for (_, w) in pts.iter() {
        below.push(below.last().copied().unwrap_or(0.0) + w);
    }
    let target = below[n] * lo_ranks as f64 / ranks as f64;
    let k0 = below.partition_point(|&w| w < target).clamp(1, n.max(1));
    // Candidate cuts: between pts[k-1] and pts[k] where the coordinates differ.
    let differs = |k: usize| k >= 1 && k < n && pts[k - 1].0[axis] < pts[k].0[axis];
    let down = (1..k0.min(n + 1)).rev().find(|&k| differs(k));
    let up = (k0..n).find(|&k| differs(k));
    let k = match (down, up) {
        (Some(b), Some(a)) => {
            if (target - below[b]).abs() <= (below[a] - target).abs() {
                b
            } else {
                a
            }
        }
        (Some(b), None) => b,
        (None, Some(a)) => a,
        // All points share the coordinate (or there are < 2): cut above them.
        (None, None) => n,
    };
    let cut = if k >= 1 && k < n {
        0.5 * (pts[k - 1].0[axis] + pts[k].0[axis])
    } else if n > 0 {
        // Just above the last point, so it stays below.
        let v = pts[n - 1].0[axis];
        v + v.abs().max(1.0) * 1e-12
    } else {
        0.5 * (rect.min[axis].max(-1e300) + rect.max[axis].min(1e300))
    };
    let (mut low_rect, mut high_rect) = (rect, rect);
    low_rect.max[axis] = cut;
    high_rect.min[axis] = cut;
    let split_at = pts.partition_point(|p| p.0[axis] < cut);
    let (a, b) = pts.split_at_mut(split_at);
    let low = split(low_rect, a, lo_ranks, first);
    let high = split(high_rect, b, ranks - lo_ranks, first + lo_ranks);
    Node::Split {
        rect,
        low: Box::new(low),
        high: Box::new(high),
    }
}

/// The bisection tree of `p` into `ranks` rectangles, balancing the weight of fluid
/// particles (1 each) plus `solid_weight` per boundary or piston particle.
pub(crate) fn bisect(p: &Particles, ranks: usize, solid_weight: f64) -> Node {
    let mut pts: Vec<Point> = (0..p.len())
        .filter_map(|i| {
            let w = if p.kind[i] == Kind::Fluid {
                1.0
            } else {
                solid_weight
            };
            (w > 0.0).then(|| ([p.pos[i].x, p.pos[i].y], w))
        })
        .collect();
    split(Rect::ALL, &mut pts, ranks, 0)
}

/// The bisection tree of weighted horizontal points into `ranks` rectangles.
pub(crate) fn bisect_points(mut pts: Vec<Point>, ranks: usize) -> Node {
    split(Rect::ALL, &mut pts, ranks, 0)
}
