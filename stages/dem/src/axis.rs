//! Index helpers along one axis of a regular grid of nodes, shared by [`crate::Dem`] and
//! [`crate::MapGrid`]: the bracketing node pair of a fractional coordinate and the nodes inside
//! an interval.

/// Index pair and weight for fractional node coordinate `f` along an axis of `n` nodes:
/// `(i0, i1, t)` with `i1 = i0 + 1` inside the axis (the last node pairs with itself).
/// A coordinate within a few ulps outside the first or last node (`x0 + i·cell` rounding) is
/// taken as on it, so sampling a DEM's edge never drops its last row or column.
pub(crate) fn bracket(f: f64, n: usize) -> Option<(usize, usize, f64)> {
    let last = n.checked_sub(1)?;
    let slack = 16.0 * f64::EPSILON * (last as f64).max(1.0);
    // Written so that NaN fails the test.
    if !(f >= -slack && f <= last as f64 + slack) {
        return None;
    }
    let f = f.clamp(0.0, last as f64);
    let i0 = (f.floor() as usize).min(last);
    Some((i0, (i0 + 1).min(last), f - i0 as f64))
}

/// Indices `i` of an axis of `n` nodes at `start + i·step` with `a ≤ coordinate ≤ b`
/// (a tolerance of 1e-9 steps keeps nodes exactly on an edge).
pub(crate) fn index_range(
    a: f64,
    b: f64,
    start: f64,
    step: f64,
    n: usize,
) -> Option<std::ops::Range<usize>> {
    let lo = ((a - start) / step - 1e-9).ceil().max(0.0);
    let hi = ((b - start) / step + 1e-9).floor().min(n as f64 - 1.0);
    (lo.is_finite() && hi.is_finite() && lo <= hi).then(|| lo as usize..hi as usize + 1)
}
