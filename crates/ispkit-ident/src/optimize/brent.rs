//! A bracketed root finder for one equation `f(x) = 0` whose evaluations are
//! expensive (each one of `ispkit calibrate` runs a campaign, or a fit and a
//! campaign): Brent's method (Brent 1973, *Algorithms for Minimization
//! without Derivatives*, ch. 4, the `zeroin` procedure), with an outward
//! search for the bracket.
//!
//! Brent's method keeps a bracket `[b, c]` with `f(b) f(c) <= 0` at every
//! step and tries inverse quadratic (or secant) interpolation, falling back
//! to bisection whenever the interpolated step would leave the bracket or
//! shrink it too slowly. It therefore converges superlinearly on a smooth
//! `f` and never worse than bisection on any continuous one, and a small
//! evaluation noise (a fit refitted at every point) can at worst slow it to
//! bisection: it never diverges, which a secant or Newton iteration may.
//!
//! It stops when `|f(b)| <= f_tolerance`, when the bracket is narrower than
//! `2 (2 eps |b| + x_tolerance / 2)`, or after `max_evaluations`.

use serde::Serialize;

/// Settings of [`brent`] and [`bracket_and_solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrentSettings {
    /// Converged when `|f(x)| <= f_tolerance`.
    pub f_tolerance: f64,
    /// Converged when the bracket is about this narrow (in `x`'s units).
    pub x_tolerance: f64,
    /// Most evaluations of `f`, the bracket's included.
    pub max_evaluations: usize,
}

/// Why [`brent`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BrentTermination {
    /// `|f(x)| <= f_tolerance`.
    Converged,
    /// The bracket shrank below `x_tolerance` without `|f|` reaching
    /// `f_tolerance` (a discontinuity, or noise larger than the tolerance).
    BracketCollapsed,
    /// `f` has the same sign at both ends (and, for
    /// [`bracket_and_solve`], at every point of the outward search).
    NotBracketed,
    /// The evaluation budget ran out.
    MaxEvaluations,
}

/// The outcome of [`brent`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BrentResult {
    /// The best point found: the smallest `|f|`, or, when the bracket
    /// collapsed, the end of the collapsed bracket where the sign changes.
    pub x: f64,
    /// `f` there.
    pub f: f64,
    /// Evaluations of `f`.
    pub evaluations: usize,
    /// Why it stopped.
    pub termination: BrentTermination,
}

impl BrentResult {
    /// True when `|f(x)| <= f_tolerance`.
    pub fn is_converged(&self) -> bool {
        self.termination == BrentTermination::Converged
    }
}

/// Counts evaluations and keeps the best point.
struct Tracked<F> {
    f: F,
    evaluations: usize,
    best: (f64, f64),
}

impl<F, E> Tracked<F>
where
    F: FnMut(f64) -> Result<f64, E>,
{
    fn eval(&mut self, x: f64) -> Result<f64, E> {
        let y = (self.f)(x)?;
        self.evaluations += 1;
        if y.is_finite() && (self.best.1.is_nan() || y.abs() < self.best.1.abs()) {
            self.best = (x, y);
        }
        Ok(y)
    }

    fn result(&self, termination: BrentTermination) -> BrentResult {
        BrentResult {
            x: self.best.0,
            f: self.best.1,
            evaluations: self.evaluations,
            termination,
        }
    }
}

/// Brent's method on `[a, b]` (module docs). `f` may fail (its error is
/// passed through); a non-finite value of `f` stops the search as
/// [`BrentTermination::NotBracketed`] if it is at an end, and otherwise is
/// treated by bisection towards the finite end.
pub fn brent<F, E>(f: F, a: f64, b: f64, settings: &BrentSettings) -> Result<BrentResult, E>
where
    F: FnMut(f64) -> Result<f64, E>,
{
    let mut t = Tracked {
        f,
        evaluations: 0,
        best: (f64::NAN, f64::NAN),
    };
    let fa = t.eval(a)?;
    if fa.abs() <= settings.f_tolerance {
        return Ok(t.result(BrentTermination::Converged));
    }
    let fb = t.eval(b)?;
    solve(&mut t, (a, fa), (b, fb), settings)
}

/// Brent's method from two evaluated ends.
fn solve<F, E>(
    t: &mut Tracked<F>,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
    s: &BrentSettings,
) -> Result<BrentResult, E>
where
    F: FnMut(f64) -> Result<f64, E>,
{
    if fb.abs() <= s.f_tolerance {
        t.best = (b, fb);
        return Ok(t.result(BrentTermination::Converged));
    }
    if fa.abs() <= s.f_tolerance {
        t.best = (a, fa);
        return Ok(t.result(BrentTermination::Converged));
    }
    if !(fa.is_finite() && fb.is_finite()) || fa.signum() == fb.signum() {
        return Ok(t.result(BrentTermination::NotBracketed));
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    loop {
        if fb.signum() == fc.signum() {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * s.x_tolerance;
        let m = 0.5 * (c - b);
        if fb.abs() <= s.f_tolerance {
            t.best = (b, fb);
            return Ok(t.result(BrentTermination::Converged));
        }
        if m.abs() <= tol {
            // The sign changes within `tol` of `b`: that is the answer.
            t.best = (b, fb);
            return Ok(t.result(BrentTermination::BracketCollapsed));
        }
        if t.evaluations >= s.max_evaluations {
            return Ok(t.result(BrentTermination::MaxEvaluations));
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // Interpolation: secant if only two distinct points, else
            // inverse quadratic.
            let r3 = fb / fa;
            // `a` and `c` the same point: only two distinct points known.
            let (mut p, mut q) = if a.to_bits() == c.to_bits() {
                (2.0 * m * r3, 1.0 - r3)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    r3 * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (r3 - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = d;
            }
        } else {
            d = m;
            e = d;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = t.eval(b)?;
        if !fb.is_finite() {
            // Step back to bisection between the finite ends.
            b = a + 0.5 * (c - a);
            fb = t.eval(b)?;
            if !fb.is_finite() {
                return Ok(t.result(BrentTermination::NotBracketed));
            }
            d = b - a;
            e = d;
        }
    }
}

/// Finds a bracket by an outward search from `x0` and solves in it.
///
/// Evaluates `f(x0)` and `f(x0 + step)`; while they have the same sign, it
/// steps further from `x0` on the side where `|f|` is smaller (the root lies
/// that way for a monotone `f`), doubling the step each time, within
/// `[lower, upper]`. Then [`brent`] on the last two points.
pub fn bracket_and_solve<F, E>(
    f: F,
    x0: f64,
    step: f64,
    [lower, upper]: [f64; 2],
    settings: &BrentSettings,
) -> Result<BrentResult, E>
where
    F: FnMut(f64) -> Result<f64, E>,
{
    let mut t = Tracked {
        f,
        evaluations: 0,
        best: (f64::NAN, f64::NAN),
    };
    let x0 = x0.clamp(lower, upper);
    let f0 = t.eval(x0)?;
    if f0.abs() <= settings.f_tolerance {
        return Ok(t.result(BrentTermination::Converged));
    }
    let mut step = if step == 0.0 || !step.is_finite() {
        1.0
    } else {
        step
    };
    let mut x1 = (x0 + step).clamp(lower, upper);
    if x1.to_bits() == x0.to_bits() {
        step = -step;
        x1 = (x0 + step).clamp(lower, upper);
    }
    let mut f1 = t.eval(x1)?;
    let (mut xa, mut fa) = (x0, f0);
    let mut seen = vec![x0.to_bits(), x1.to_bits()];
    while fa.is_finite() && f1.is_finite() && fa.signum() == f1.signum() {
        if t.evaluations >= settings.max_evaluations {
            return Ok(t.result(BrentTermination::NotBracketed));
        }
        // Go on past the end with the smaller |f|.
        let (from, toward) = if f1.abs() < fa.abs() {
            ((xa, fa), (x1, f1))
        } else {
            ((x1, f1), (xa, fa))
        };
        let dir = (toward.0 - from.0).signum();
        step = 2.0 * step.abs();
        let next = (toward.0 + dir * step).clamp(lower, upper);
        // A limit reached, or a point already evaluated (the search turned
        // back at a limit): no sign change within the limits.
        if seen.contains(&next.to_bits()) {
            return Ok(t.result(BrentTermination::NotBracketed));
        }
        seen.push(next.to_bits());
        (xa, fa) = toward;
        x1 = next;
        f1 = t.eval(x1)?;
    }
    solve(&mut t, (xa, fa), (x1, f1), settings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(max: usize) -> BrentSettings {
        BrentSettings {
            f_tolerance: 1e-12,
            x_tolerance: 1e-14,
            max_evaluations: max,
        }
    }

    fn ok(f: impl Fn(f64) -> f64) -> impl FnMut(f64) -> Result<f64, ()> {
        move |x| Ok(f(x))
    }

    #[test]
    fn finds_the_cube_root_of_two_superlinearly() {
        // x^3 - 2 = 0: 2^(1/3) = 1.259921049894873...
        let r = brent(ok(|x| x * x * x - 2.0), 0.0, 3.0, &settings(60)).unwrap();
        assert!(r.is_converged());
        assert!((r.x - 2f64.cbrt()).abs() < 1e-12, "{}", r.x);
        // Bisection would need log2(3 / 1e-12) = 42 evaluations.
        assert!(r.evaluations < 15, "{}", r.evaluations);
    }

    #[test]
    fn a_linear_function_takes_one_secant_step() {
        // f(x) = 3 x - 1 on [0, 1]: the secant through both ends is exact.
        let r = brent(ok(|x| 3.0 * x - 1.0), 0.0, 1.0, &settings(10)).unwrap();
        assert!(r.is_converged());
        assert!((r.x - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(r.evaluations, 3);
    }

    #[test]
    fn a_step_function_collapses_the_bracket_at_its_jump() {
        // No root, a sign change at 0.3: the bracket shrinks onto it.
        let s = BrentSettings {
            f_tolerance: 1e-6,
            x_tolerance: 1e-9,
            max_evaluations: 200,
        };
        let r = brent(ok(|x| if x < 0.3 { -1.0 } else { 1.0 }), 0.0, 1.0, &s).unwrap();
        assert_eq!(r.termination, BrentTermination::BracketCollapsed);
        assert!((r.x - 0.3).abs() < 1e-8, "{}", r.x);
        // Never slower than bisection by more than Brent's bound: here
        // log2(1 / 1e-9) = 30 halvings.
        assert!(r.evaluations <= 2 + 3 * 30, "{}", r.evaluations);
    }

    #[test]
    fn same_signs_are_not_a_bracket() {
        let r = brent(ok(|x| x * x + 1.0), -1.0, 2.0, &settings(10)).unwrap();
        assert_eq!(r.termination, BrentTermination::NotBracketed);
        assert_eq!(r.evaluations, 2);
        // The best point is the end with the smaller |f|.
        assert_eq!(r.x.to_bits(), (-1.0f64).to_bits());
    }

    #[test]
    fn the_budget_stops_it_and_errors_pass_through() {
        let r = brent(ok(|x| x.exp() - 10.0), 0.0, 10.0, &settings(4)).unwrap();
        assert_eq!(r.termination, BrentTermination::MaxEvaluations);
        assert_eq!(r.evaluations, 4);
        let mut n = 0;
        let e = brent(
            |x: f64| {
                n += 1;
                if n == 3 {
                    Err("campaign failed")
                } else {
                    Ok(x)
                }
            },
            -1.0,
            2.0,
            &settings(10),
        )
        .unwrap_err();
        assert_eq!(e, "campaign failed");
    }

    #[test]
    fn the_outward_search_finds_a_root_far_from_the_start() {
        // ln x - 3 = 0 at x = e^3 = 20.09, started at 1 with a step of 0.5:
        // steps 0.5, 1, 2, 4, 8, 16 reach 32.5 > e^3.
        let r = bracket_and_solve(
            ok(|x: f64| x.ln() - 3.0),
            1.0,
            0.5,
            [1e-3, 1e3],
            &settings(60),
        )
        .unwrap();
        assert!(r.is_converged());
        assert!((r.x - 3f64.exp()).abs() < 1e-9, "{}", r.x);
        // A root on the other side of the start: the search turns round.
        let r =
            bracket_and_solve(ok(|x: f64| x - 0.2), 1.0, 0.5, [0.0, 10.0], &settings(60)).unwrap();
        assert!(r.is_converged());
        assert!((r.x - 0.2).abs() < 1e-12);
        // No root within the limits.
        let r =
            bracket_and_solve(ok(|x: f64| x + 5.0), 1.0, 0.5, [-2.0, 10.0], &settings(60)).unwrap();
        assert_eq!(r.termination, BrentTermination::NotBracketed);
        assert_eq!(r.x.to_bits(), (-2.0f64).to_bits());
    }

    #[test]
    fn a_function_without_a_root_stops_at_the_limits() {
        // |f| has its minimum inside and grows to both sides: the search
        // goes to one limit, turns, reaches the other and stops there,
        // without evaluating a limit twice.
        let mut xs = Vec::new();
        let r = bracket_and_solve(
            |x: f64| -> Result<f64, ()> {
                xs.push(x);
                Ok((x - 0.3).powi(2) + 1.0)
            },
            0.0,
            0.25,
            [-3.0, 3.0],
            &settings(60),
        )
        .unwrap();
        assert_eq!(r.termination, BrentTermination::NotBracketed);
        let mut sorted: Vec<u64> = xs.iter().map(|x| x.to_bits()).collect();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), xs.len(), "{xs:?}");
        assert!(xs.len() < 12, "{xs:?}");
        assert!((r.x - 0.25).abs() < 1e-12, "the best point: {}", r.x);
    }

    #[test]
    fn a_point_already_within_tolerance_costs_one_evaluation() {
        let r =
            bracket_and_solve(ok(|x: f64| x - 1.0), 1.0, 0.5, [0.0, 2.0], &settings(10)).unwrap();
        assert!(r.is_converged());
        assert_eq!(r.evaluations, 1);
    }
}
