//! Recursive coordinate bisection in x and y, balanced by fluid particle count.

use runup_state::{Kind, Particles};

/// A horizontal rectangle [min, max) in x and y (unbounded sides are infinite); subdomains
/// reach over all z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Lower corner (x, y) [m].
    pub min: [f64; 2],
    /// Upper corner (x, y) [m].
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

/// Splits `rect` holding the fluid points `pts` among `ranks` ranks (numbered from `first`):
/// the cut runs across the longer horizontal side of the points' bounding box, at the gap
/// between distinct coordinates that puts the share nearest ranks_low/ranks of the points
/// below it.
fn split(rect: Rect, pts: &mut [[f64; 2]], ranks: usize, first: usize) -> Node {
    if ranks == 1 {
        return Node::Leaf { rank: first, rect };
    }
    let lo_ranks = ranks / 2;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts.iter() {
        for c in 0..2 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let axis = usize::from(hi[1] - lo[1] > hi[0] - lo[0]);
    pts.sort_unstable_by(|a, b| a[axis].total_cmp(&b[axis]));
    let n = pts.len();
    let target = n as f64 * lo_ranks as f64 / ranks as f64;
    // Candidate cuts: between sorted[k-1] and sorted[k] where the values differ.
    let k0 = (target.round() as usize).clamp(1, n.saturating_sub(1).max(1));
    let differs = |k: usize| k >= 1 && k < n && pts[k - 1][axis] < pts[k][axis];
    let below = (1..=k0).rev().find(|&k| differs(k));
    let above = (k0..n).find(|&k| differs(k));
    let k = match (below, above) {
        (Some(b), Some(a)) => {
            if (target - b as f64).abs() <= (a as f64 - target).abs() {
                b
            } else {
                a
            }
        }
        (Some(b), None) => b,
        (None, Some(a)) => a,
        // All points share the coordinate (or there are < 2): cut at it.
        (None, None) => k0.min(n),
    };
    let cut = if k >= 1 && k < n {
        0.5 * (pts[k - 1][axis] + pts[k][axis])
    } else if n > 0 {
        pts[n - 1][axis]
    } else {
        0.5 * (rect.min[axis].max(-1e300) + rect.max[axis].min(1e300))
    };
    let (mut low_rect, mut high_rect) = (rect, rect);
    low_rect.max[axis] = cut;
    high_rect.min[axis] = cut;
    let split_at = pts.partition_point(|p| p[axis] < cut);
    let (a, b) = pts.split_at_mut(split_at);
    let low = split(low_rect, a, lo_ranks, first);
    let high = split(high_rect, b, ranks - lo_ranks, first + lo_ranks);
    Node::Split {
        rect,
        low: Box::new(low),
        high: Box::new(high),
    }
}

/// The bisection tree of `p`'s fluid particles into `ranks` rectangles.
pub(crate) fn bisect(p: &Particles, ranks: usize) -> Node {
    let mut pts: Vec<[f64; 2]> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| [p.pos[i].x, p.pos[i].y])
        .collect();
    split(Rect::ALL, &mut pts, ranks, 0)
}
