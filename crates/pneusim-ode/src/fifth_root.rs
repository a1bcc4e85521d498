//! x^(−1/5), the error root of the step-size controllers of order 5 (DOPRI5, Rodas5P).
//!
//! The controller's proposal `h_new = h·clamp(safety·err^{−1/q}, fac_min, fac_max)` is the
//! last link of the chain from one step to the next: the next step's stages wait for it.
//! The C library's `pow(err, 0.2)` takes about 90 cycles from argument to result on the Zen 3
//! machine of the README, and a division by its result 13 more; this takes about 55 and
//! leaves no division behind (measured: 115 cycles of extra latency per accepted step made the
//! presets 5.5 % slower, so the chain is the run's critical path).
//!
//! # Method
//!
//! With x = 2^e·m, m ∈ [1, 2), and e = 5k + r, r ∈ {0, …, 4}:
//!
//! ```text
//! x^(−1/5) = 2^(−k) · 2^(−r/5) · m^(−1/5)
//! p₀ = P(2m − 3)                                  P: degree-4 interpolant of m^(−1/5), ≤ 2.3e-5
//! t  = 1 − m·p₀⁵                                  (|t| ≤ 1.2e-4, every factor of order 1)
//! m^(−1/5) = p₀·(1 − t)^(−1/5) ≈ p₀·(1 + t/5 + 3t²/25 + 11t³/125)
//! ```
//!
//! The factor 2^(−k)·2^(−r/5) comes from the exponent alone (a table of five), in parallel
//! with the polynomial.
//!
//! P is the interpolant at the five Chebyshev nodes of s = 2m − 3 ∈ [−1, 1], in powers of s,
//! evaluated by Estrin's scheme. The binomial series cut after t³ leaves 0.0704·t⁴ < 2e-17;
//! the result is within 2 ulp of x^(−1/5) over the whole normal range (tested), closer than
//! `x.powf(-0.2)`, whose exponent is not quite −1/5, at the ends of the range.
//! Zero, subnormal, infinite and NaN arguments go to `powf` (∞ for 0, 0 for ∞, NaN for NaN).

/// P(s) ≈ ((s + 3)/2)^(−1/5) on s ∈ [−1, 1], lowest power first: the interpolant at the
/// Chebyshev nodes cos((j + ½)π/5), j = 0 … 4.
const P: [f64; 5] = [
    0.9221079114817278,
    -0.06139551101136026,
    0.012272041101769932,
    -0.0033120544417719316,
    0.0008903358552408399,
];

/// 2^(−r/5), r = 0 … 4.
const TWO_TO_MINUS_FIFTHS: [f64; 5] =
    [1.0, 0.8705505632961241, 0.757858283255199, 0.6597539553864471, 0.5743491774985174];

/// x^(−1/5) for x ≥ 0 (see the module docs): ∞ at 0, NaN for NaN and x < 0.
#[inline]
pub(crate) fn inverse_fifth_root(x: f64) -> f64 {
    if !(f64::MIN_POSITIVE..=f64::MAX).contains(&x) {
        return cold_inverse_fifth_root(x);
    }
    let bits = x.to_bits();
    let e = (bits >> 52) as i32 - 1023;
    let (k, r) = (e.div_euclid(5), e.rem_euclid(5) as usize);
    // 2^(−r/5)·2^(−k), k ∈ [−205, 204]: a normal number, ready long before m^(−1/5) is.
    let scale = TWO_TO_MINUS_FIFTHS[r] * f64::from_bits(((1023 - k) as u64) << 52);
    let m = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
    let s = m.mul_add(2.0, -3.0);
    let s2 = s * s;
    let p0 = P[4].mul_add(s2 * s2, P[3].mul_add(s, P[2]).mul_add(s2, P[1].mul_add(s, P[0])));
    // m^(−1/5) = p₀·(1 − t)^(−1/5), t = 1 − m·p₀⁵ with one rounding of the product.
    let p2 = p0 * p0;
    let t = (-m).mul_add(p2 * p2 * p0, 1.0);
    let series = t.mul_add(t.mul_add(0.088, 0.12), 0.2);
    (p0 * t).mul_add(series, p0) * scale
}

/// `powf` for the arguments [`inverse_fifth_root`] does not take (kept out of line).
#[cold]
#[inline(never)]
fn cold_inverse_fifth_root(x: f64) -> f64 {
    x.powf(-0.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Units in the last place between `got` and `want` (both positive and finite).
    fn ulps(got: f64, want: f64) -> f64 {
        (got - want).abs() / (want * f64::EPSILON)
    }

    /// x^(−1/5) for a normal x from `powf` on a bounded argument: −0.2 is not −1/5 (it is
    /// 1.1e-17 larger), so `x.powf(-0.2)` is off the root by 1.1e-17·|ln x|, up to 35 ulp at
    /// the ends of the range. With x = 2^(5k)·a, a ∈ [1, 32), the root is 2^(−k)·a^(−1/5), and
    /// `a.powf(-0.2)` is off by at most 0.2 ulp for that.
    fn reference(x: f64) -> f64 {
        let e = (x.to_bits() >> 52) as i32 - 1023;
        let k = e.div_euclid(5);
        // a = x / 2^(5k) in two exact halvings (2^(5k) alone can overflow).
        let a = x * 2f64.powi(-5 * k / 2) * 2f64.powi(-5 * k + 5 * k / 2);
        a.powf(-0.2) * 2f64.powi(-k)
    }

    #[test]
    fn the_interpolant_is_within_its_stated_error() {
        let mut worst: f64 = 0.0;
        for i in 0..=100_000 {
            let m = 1.0 + f64::from(i) / 100_000.0;
            let s = 2.0 * m - 3.0;
            let poly = P.iter().rev().fold(0.0, |acc, &c| acc * s + c);
            worst = worst.max((poly / m.powf(-0.2) - 1.0).abs());
        }
        println!("interpolant: worst relative error {worst:.3e}");
        assert!(worst < 2.3e-5, "{worst:e}");
        for (r, &c) in TWO_TO_MINUS_FIFTHS.iter().enumerate() {
            assert!(ulps(c, 2f64.powf(-(r as f64) / 5.0)) <= 0.5, "2^(-{r}/5)");
        }
    }

    #[test]
    fn within_two_ulp_of_the_root_over_the_normal_range() {
        // Every exponent (all five residues r), and mantissas across [1, 2) including its ends.
        let mut worst: f64 = 0.0;
        for e in -1022..=1023 {
            for j in 0..64 {
                let m = 1.0 + f64::from(j) / 64.0 + 1e-3 * f64::from(j % 7);
                for m in [m.min(2.0 - f64::EPSILON), 2.0 - f64::EPSILON] {
                    let x = m * 2f64.powi(e);
                    if !x.is_finite() || x < f64::MIN_POSITIVE {
                        continue;
                    }
                    let (got, want) = (inverse_fifth_root(x), reference(x));
                    let d = ulps(got, want);
                    assert!(d <= 2.0, "x = {x:e}: {got:e} against {want:e} ({d:.2} ulp)");
                    worst = worst.max(d);
                }
            }
        }
        println!("worst {worst:.2} ulp");
        // The errors a controller sees, 1e-3 … 30 in fine steps (where `powf(-0.2)` is as
        // good a reference), and powers of ten.
        for i in 1..=30_000 {
            let x = f64::from(i) / 1000.0;
            assert!(ulps(inverse_fifth_root(x), x.powf(-0.2)) <= 2.0, "x = {x}");
        }
        for p in -300..=300 {
            let x = 10f64.powi(p);
            assert!(ulps(inverse_fifth_root(x), reference(x)) <= 2.0, "x = 1e{p}");
        }
    }

    #[test]
    fn exact_where_the_root_is_exact() {
        for (x, want) in
            [(1.0, 1.0), (32.0, 0.5), (1.0 / 32.0, 2.0), (1e5, 0.1), (2f64.powi(-1020), 2f64.powi(204))]
        {
            assert!(ulps(inverse_fifth_root(x), want) <= 1.0, "{x:e}: {}", inverse_fifth_root(x));
        }
    }

    #[test]
    fn special_arguments_follow_powf() {
        assert_eq!(inverse_fifth_root(0.0), f64::INFINITY);
        assert_eq!(inverse_fifth_root(f64::INFINITY), 0.0);
        assert!(inverse_fifth_root(f64::NAN).is_nan());
        assert!(inverse_fifth_root(-1.0).is_nan());
        let sub = 1e-310;
        assert!(ulps(inverse_fifth_root(sub), sub.powf(-0.2)) <= 1.0);
        for x in [f64::MAX, f64::MIN_POSITIVE] {
            assert!(ulps(inverse_fifth_root(x), reference(x)) <= 2.0, "{x:e}");
        }
    }
}
