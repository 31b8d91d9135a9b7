//! Dormand–Prince 5(4) with Shampine's 4th-order dense output (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, §II.5 and §II.6; coefficients as in Hairer's `dopri5`).
//!
//! Seven stages, first same as last: the 5th-order solution propagates, the embedded 4th-order
//! one gives the error estimate `e = h Σ eᵢ kᵢ`.

use super::{scaled_norm, Attempt, Rhs, Stepper};
use crate::error::Fault;
use crate::model::State;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Adaptive Dormand–Prince 5(4).
#[derive(Clone, Debug)]
pub struct DormandPrince<const N: usize> {
    atol: f64,
    rtol: f64,
    /// Dense-output coefficients `r₁..r₅` of the last attempt.
    r: [State<N>; 5],
}

impl<const N: usize> DormandPrince<N> {
    /// A stepper whose error estimate is scaled by `atol + rtol |x|`.
    pub fn new(atol: f64, rtol: f64) -> Self {
        DormandPrince {
            atol,
            rtol,
            r: [State::zeros(); 5],
        }
    }
}

impl<const N: usize> Stepper<N> for DormandPrince<N> {
    fn order(&self) -> u32 {
        5
    }

    fn adaptive(&self) -> bool {
        true
    }

    fn attempt<F>(
        &mut self,
        field: &mut F,
        t: f64,
        x: &State<N>,
        f0: &State<N>,
        h: f64,
    ) -> Result<Attempt<N, F::Extra>, Fault>
    where
        F: Rhs<N>,
    {
        let k1 = *f0;
        let (k2, _) = field.eval(t + C2 * h, &(x + k1 * (h * A21)))?;
        let (k3, _) = field.eval(t + C3 * h, &(x + (k1 * A31 + k2 * A32) * h))?;
        let (k4, _) = field.eval(t + C4 * h, &(x + (k1 * A41 + k2 * A42 + k3 * A43) * h))?;
        let (k5, _) = field.eval(
            t + C5 * h,
            &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
        )?;
        let (k6, _) = field.eval(
            t + h,
            &(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
        )?;
        let x1 = x + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
        let (k7, extra) = field.eval(t + h, &x1)?;
        let err = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let dof = field.degrees_of_freedom();
        let error = scaled_norm(&err, x, &x1, self.atol, self.rtol, dof);

        let ydiff = x1 - x;
        let bspl = k1 * h - ydiff;
        self.r = [
            *x,
            ydiff,
            bspl,
            ydiff - k7 * h - bspl,
            (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h,
        ];
        Ok(Attempt {
            x: x1,
            f: Some((k7, extra)),
            error,
        })
    }

    fn interpolate(&self, theta: f64) -> State<N> {
        let t1 = 1.0 - theta;
        let [r1, r2, r3, r4, r5] = &self.r;
        r1 + (r2 + (r3 + (r4 + r5 * t1) * theta) * t1) * theta
    }
}
