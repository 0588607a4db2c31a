//! Macros the solver's rooms share (defined before them).

/// The lanes' sink on one rank: the rates straight into the slots (a macro, so only the
/// fields it names are borrowed).
macro_rules! slot_sink {
    ($s:ident, $momentum:expr) => {
        lanes::Slots::new(
            (&$s.grid.fluid.order, &$s.grid.solid.order),
            &mut $s.drho,
            &mut $s.acc,
            &$s.p.mass,
            &mut $s.powers,
            (&mut $s.recv, $momentum),
        )
    };
}

/// Calls `$body` with `$k` bound to the concrete kernel.
macro_rules! with_kernel {
    ($kernel:expr, $k:ident => $body:expr) => {
        match $kernel {
            KernelImpl::Cubic($k) => $body,
            KernelImpl::Wendland($k) => $body,
        }
    };
}
