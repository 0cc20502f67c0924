//! Robust kernels: how an edge's squared error is down-weighted.

/// A robust kernel `rho(s)` applied to an edge's squared error `s = e^T Omega e`.
///
/// The optimizer minimizes `sum rho(s)` and linearizes it as g2o does: the edge's
/// information is scaled by `rho'(s)` (iteratively reweighted least squares;
/// g2o's `robustInformation`, Ceres' `LossFunction` without its second-order
/// correction). `delta` is in the units of the residual, not of `s`.
///
/// | kernel | `rho(s)` | `rho'(s)` |
/// |---|---|---|
/// | `Huber` | `s` if `s <= d^2`, else `2 d sqrt(s) - d^2` | `1`, else `d / sqrt(s)` |
/// | `Cauchy` | `d^2 ln(1 + s / d^2)` | `1 / (1 + s / d^2)` |
/// | `GemanMcClure` | `d^2 s / (d^2 + s)` | `d^4 / (d^2 + s)^2` |
///
/// All three equal `s` to first order at `s = 0`, so a small residual is not reweighted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kernel {
    /// Quadratic near zero, linear in `|e|` beyond `delta`.
    Huber {
        /// The threshold on `sqrt(s)`.
        delta: f64,
    },
    /// Logarithmic growth beyond `delta`.
    Cauchy {
        /// The scale on `sqrt(s)`.
        delta: f64,
    },
    /// Bounded: every outlier costs at most `delta^2`.
    GemanMcClure {
        /// The scale on `sqrt(s)`.
        delta: f64,
    },
}

impl Kernel {
    /// `(rho(s), rho'(s))` for a squared error `s >= 0`.
    pub fn evaluate(&self, s: f64) -> (f64, f64) {
        (self.rho(s), self.weight(s))
    }

    /// `rho(s)`, the cost of a squared error `s >= 0`.
    pub fn rho(&self, s: f64) -> f64 {
        match *self {
            Kernel::Huber { delta } => {
                let d2 = delta * delta;
                if s <= d2 { s } else { 2.0 * delta * s.sqrt() - d2 }
            }
            Kernel::Cauchy { delta } => {
                let d2 = delta * delta;
                d2 * (s / d2).ln_1p()
            }
            Kernel::GemanMcClure { delta } => {
                let d2 = delta * delta;
                d2 * s / (d2 + s)
            }
        }
    }

    /// `rho'(s)`, the weight of the edge's information at a squared error
    /// `s >= 0`.
    pub fn weight(&self, s: f64) -> f64 {
        match *self {
            Kernel::Huber { delta } => {
                if s <= delta * delta {
                    1.0
                } else {
                    delta / s.sqrt()
                }
            }
            Kernel::Cauchy { delta } => 1.0 / (1.0 + s / (delta * delta)),
            Kernel::GemanMcClure { delta } => {
                let d2 = delta * delta;
                let den = d2 + s;
                d2 * d2 / (den * den)
            }
        }
    }
}

/// `rho(s)` of an optional kernel alone; `None` is the plain square.
pub(crate) fn robust_cost(kernel: Option<&Kernel>, s: f64) -> f64 {
    kernel.map_or(s, |k| k.rho(s))
}

/// `rho'(s)` of an optional kernel alone: for a linearization whose cost is
/// known.
pub(crate) fn robust_weight(kernel: Option<&Kernel>, s: f64) -> f64 {
    kernel.map_or(1.0, |k| k.weight(s))
}

/// `(rho(s), rho'(s))` of an optional kernel; `None` is the plain square.
pub(crate) fn robustify(kernel: Option<&Kernel>, s: f64) -> (f64, f64) {
    match kernel {
        None => (s, 1.0),
        Some(k) => k.evaluate(s),
    }
}
