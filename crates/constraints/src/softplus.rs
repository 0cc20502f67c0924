//! The paper's two softplus losses (Eqs. 19 and 20) and their use as
//! least-squares residuals.

/// A softplus loss of the paper, with its hyper-parameters.
///
/// - [`Softplus::Rising`], `S1(x) = (1 / gamma) ln(1 + exp(beta (x - t)))` (Eq. 19):
///   gentle below `t`, growing with slope `beta / gamma` above; penalizes `x > t`.
/// - [`Softplus::Falling`], `S2(x) = (1 / gamma) ln(1 + exp(-beta x))` (Eq. 20):
///   penalizes `x < 0`.
///
/// Paper values: `gamma = 100`, `beta = 10`, `t = t4 = cos^2 80 deg` for S1.
/// `x` is dimensionless in Eqs. 18 and 27 and in metres times the orientation
/// score in Eqs. 20, 25 and 26 (docs/constraints.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Softplus {
    /// `S1`, Eq. 19.
    Rising {
        /// `gamma`, the inverse scale of the loss. Paper: 100.
        gamma: f64,
        /// `beta`, the sharpness. Paper: 10.
        beta: f64,
        /// The knee `t`. Paper: `t4 = cos^2 80 deg`.
        threshold: f64,
    },
    /// `S2`, Eq. 20.
    Falling {
        /// `gamma`. Paper: 100.
        gamma: f64,
        /// `beta`. Paper: 10.
        beta: f64,
    },
}

/// `(ln(1 + exp(z)), 1 / (1 + exp(-z)))`, the softplus and its derivative
/// (the logistic function), without overflow and with one `exp`: both are
/// written in `exp(-|z|)`, the expressions each would use alone, so the
/// values are the same to the bit.
fn log1p_exp_and_logistic(z: f64) -> (f64, f64) {
    let e = (-z.abs()).exp();
    let softplus = z.max(0.0) + e.ln_1p();
    let logistic = if z >= 0.0 { 1.0 / (1.0 + e) } else { e / (1.0 + e) };
    (softplus, logistic)
}

impl Softplus {
    /// The paper's `S1` (Eq. 19): `gamma = 100`, `beta = 10`, `t4 = cos^2 80 deg`.
    pub fn paper_s1() -> Self {
        let c = 80f64.to_radians().cos();
        Softplus::Rising { gamma: 100.0, beta: 10.0, threshold: c * c }
    }

    /// The paper's `S2` (Eq. 20): `gamma = 100`, `beta = 10`.
    pub fn paper_s2() -> Self {
        Softplus::Falling { gamma: 100.0, beta: 10.0 }
    }

    /// `(S(x), S'(x))`. Both are finite for every finite `x`; `S > 0`.
    pub fn evaluate(&self, x: f64) -> (f64, f64) {
        match *self {
            Softplus::Rising { gamma, beta, threshold } => {
                let (softplus, logistic) = log1p_exp_and_logistic(beta * (x - threshold));
                (softplus / gamma, beta / gamma * logistic)
            }
            Softplus::Falling { gamma, beta } => {
                let (softplus, logistic) = log1p_exp_and_logistic(-beta * x);
                (softplus / gamma, -beta / gamma * logistic)
            }
        }
    }

    /// The loss as a residual: `e = sqrt(2 S(x))`, so that `e^2` is twice the
    /// paper's cost, matching the reprojection and bone terms, whose paper costs
    /// carry a factor 1/2 (Eqs. 22 and 23). Returns `(e, de/dx)`.
    ///
    /// `de/dx = S'(x) / e`; where `S` underflows (far on the flat side) the
    /// asymptote `S ~ exp(z) / gamma` gives `de/dx = (beta / sqrt(2 gamma)) exp(z / 2)`
    /// with the sign of `S'`, so the derivative is never `0 / 0`.
    pub fn residual(&self, x: f64) -> (f64, f64) {
        let (s, ds) = self.evaluate(x);
        let e = (2.0 * s).sqrt();
        if e > 1e-150 {
            return (e, ds / e);
        }
        let (gamma, beta, z, sign) = match *self {
            Softplus::Rising { gamma, beta, threshold } => {
                (gamma, beta, beta * (x - threshold), 1.0)
            }
            Softplus::Falling { gamma, beta } => (gamma, beta, -beta * x, -1.0),
        };
        (e, sign * beta / (2.0 * gamma).sqrt() * (0.5 * z).exp())
    }
}
