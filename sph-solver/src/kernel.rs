//! SPH smoothing kernels, dispatched statically (`K: Kernel` type parameter) because they
//! are evaluated for every particle pair of every step.

use std::f64::consts::PI;

/// A radially symmetric 3D smoothing kernel W(r, h) with compact support `SUPPORT · h`.
pub trait Kernel: Send + Sync + 'static {
    /// Support radius in units of h.
    const SUPPORT: f64;
    /// W(r, h) (1/m³).
    fn value(r: f64, h: f64) -> f64;
    /// The kernel's shape: W(r, h) = shape(r/h) · const/h³.
    fn shape(q: f64) -> f64;
    /// (1/r) ∂W/∂r (1/m⁵): ∇ᵢW(xᵢ − xⱼ) = (xᵢ − xⱼ) · `gradient_factor`. Finite at r = 0.
    fn gradient_factor(r: f64, h: f64) -> f64;
    /// [`gradient_factor`](Self::gradient_factor) from q = r/h, 1/h and h/r, which the
    /// pair loops get from one division; every piece of the kernel is evaluated and one
    /// selected, without a branch (which piece a pair falls in is not predictable).
    fn gradient_factor_of(q: f64, inv_h: f64, h_over_r: f64) -> f64;
}

/// The gradient moment κ = −Σⱼ Vⱼ (xⱼ − xᵢ)ₓ ∂W/∂xᵢ(xᵢ − xⱼ) of an infinite cubic lattice
/// of unit spacing at h = `h_over_dx`: the factor by which the plain SPH gradient of a
/// linear field is off on that lattice (exactly 1 in the continuum limit).
pub fn lattice_gradient_moment<K: Kernel>(h_over_dx: f64) -> f64 {
    let n = (K::SUPPORT * h_over_dx).ceil() as i64 + 1;
    let mut kappa = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r = ((i * i + j * j + k * k) as f64).sqrt();
                if r > 0.0 {
                    kappa += (i * i) as f64 * K::gradient_factor(r, h_over_dx);
                }
            }
        }
    }
    -kappa
}

/// Cubic B-spline (Monaghan & Lattanzio 1985), σ = 1/(π h³), q = r/h:
/// W = σ (1 − 3/2 q² + 3/4 q³) for q < 1, σ (2 − q)³/4 for 1 ≤ q < 2, else 0.
#[derive(Clone, Copy, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const SUPPORT: f64 = 2.0;

    #[inline(always)]
    fn shape(q: f64) -> f64 {
        if q < 1.0 {
            1.0 - 1.5 * q * q + 0.75 * q * q * q
        } else if q < 2.0 {
            let t = 2.0 - q;
            0.25 * t * t * t
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn value(r: f64, h: f64) -> f64 {
        Self::shape(r / h) / (PI * h * h * h)
    }

    #[inline(always)]
    fn gradient_factor(r: f64, h: f64) -> f64 {
        let q = r / h;
        let sigma = 1.0 / (PI * h * h * h * h * h);
        if q < 1.0 {
            sigma * (-3.0 + 2.25 * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -0.75 * sigma * t * t / q
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn gradient_factor_of(q: f64, inv_h: f64, h_over_r: f64) -> f64 {
        let inv_h2 = inv_h * inv_h;
        let sigma = std::f64::consts::FRAC_1_PI * inv_h2 * inv_h2 * inv_h;
        let t = 2.0 - q;
        let inner = sigma * (-3.0 + 2.25 * q);
        let outer = -0.75 * sigma * t * t * h_over_r;
        let beyond_inner = if q < 2.0 { outer } else { 0.0 };
        if q < 1.0 { inner } else { beyond_inner }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// ∫ W dV = 1, by radial quadrature.
    #[test]
    fn cubic_spline_integrates_to_one() {
        let h = 0.7;
        let n = 200_000;
        let dr = 2.0 * h / n as f64;
        let integral: f64 = (0..n)
            .map(|k| {
                let r = (k as f64 + 0.5) * dr;
                4.0 * PI * r * r * CubicSpline::value(r, h) * dr
            })
            .sum();
        assert_relative_eq!(integral, 1.0, max_relative = 1e-8);
    }

    #[test]
    fn lattice_gradient_moment_of_cubic_spline() {
        let kappa = lattice_gradient_moment::<CubicSpline>(1.2);
        assert!((kappa - 0.9817).abs() < 5e-4, "κ(1.2) = {kappa}");
        assert!((lattice_gradient_moment::<CubicSpline>(2.0) - 1.0).abs() < 1e-3);
    }

    /// The gradient factor matches a finite difference of W.
    #[test]
    fn gradient_factor_is_derivative_of_value() {
        let h = 1.3;
        for &r in &[0.1, 0.5, 1.0, 1.29, 1.31, 2.0, 2.5] {
            let d = 1e-6;
            let fd = (CubicSpline::value(r + d, h) - CubicSpline::value(r - d, h)) / (2.0 * d);
            assert_relative_eq!(CubicSpline::gradient_factor(r, h) * r, fd, epsilon = 1e-7);
        }
        for &r in &[1e-9, 0.1, 0.5, 1.0, 1.29, 1.31, 2.0, 2.5, 2.6, 3.0] {
            let fast = CubicSpline::gradient_factor_of(r / h, 1.0 / h, h / r);
            assert_relative_eq!(
                fast,
                CubicSpline::gradient_factor(r, h),
                max_relative = 1e-14
            );
        }
        assert_eq!(CubicSpline::value(2.6, h), 0.0);
        assert_eq!(CubicSpline::gradient_factor(2.6, h), 0.0);
    }
}
