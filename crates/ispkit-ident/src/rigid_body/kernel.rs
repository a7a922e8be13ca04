//! The simulation kernel of the rigid-body friction fit: many independent
//! segments of the record integrated in lock-step lanes.
//!
//! Each segment starts from its own initial rate and is integrated with
//! classic RK4 over `substeps` substeps per sample period, the torque held
//! (ZOH). Segments are packed [`LANES`] at a time into structure-of-arrays
//! groups; the per-lane arithmetic, including the friction's `exp` and `ln`,
//! is branch-free so that the compiler vectorizes it. Groups are integrated
//! in parallel with rayon and their residuals written to fixed places, so
//! the result does not depend on the number of threads.
//!
//! [`fast_exp`] and [`fast_ln`] are polynomial approximations accurate to a
//! few ulp (tested against the platform's functions over their whole range);
//! the segmented RMSE they give equals the one of `f64::powf`/`f64::exp` to
//! about 1e-11 relative (tested on IDENT-1).

// Lane loops index several arrays in step, as SIMD code reads.
#![allow(clippy::needless_range_loop)]

use rayon::prelude::*;

/// Lanes per group.
pub const LANES: usize = 16;

/// ln 2 split for Cody–Waite reduction (fdlibm's): the high part has 11
/// trailing zero bits, so `n LN2_HI` is exact for |n| < 2^11.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
const LOG2E: f64 = std::f64::consts::LOG2_E;
/// 1.5 × 2^52: adding it rounds to an integer held in the low mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// `e^x` by Cody–Waite reduction `x = n ln 2 + r`, `|r| <= ln 2 / 2`, and a
/// degree-12 Taylor polynomial (Estrin's scheme) for `e^r`.
///
/// Accuracy: relative error below 1e-15 for `x` in `[-708, 709]`; the input
/// is clamped to that range (so `fast_exp(-inf)` is about 3e-308, not 0, and
/// `fast_exp(+inf)` about 8e307). NaN gives NaN.
#[inline(always)]
pub fn fast_exp(x: f64) -> f64 {
    let x = x.clamp(-708.0, 709.0);
    let t = x * LOG2E + SHIFT;
    let n = t - SHIFT;
    let r = x - n * LN2_HI - n * LN2_LO;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    const C: [f64; 13] = [
        1.0,
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
    ];
    let p01 = C[0] + C[1] * r;
    let p23 = C[2] + C[3] * r;
    let p45 = C[4] + C[5] * r;
    let p67 = C[6] + C[7] * r;
    let p89 = C[8] + C[9] * r;
    let p1011 = C[10] + C[11] * r;
    let p03 = p01 + p23 * r2;
    let p47 = p45 + p67 * r2;
    let p8_12 = p89 + p1011 * r2 + C[12] * r4;
    let p = p03 + p47 * r4 + p8_12 * r8;
    // 2^n from the integer in t's low bits: ((n + 1023) << 52).
    let scale = f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    p * scale
}

/// `ln x` for `x > 0` by `x = 2^k m`, `m` in `[√½, √2)`, and the series of
/// `2 atanh(s)`, `s = (m - 1)/(m + 1)`, to `s^17` (musl's reduction).
///
/// Accuracy: absolute error below 2e-15 × max(1, |ln x|) for positive
/// normal `x`. `fast_ln(0)` is about -709 (finite, not -inf): callers use it
/// only where the result is multiplied by `sgn(0) = 0`. Negative, subnormal
/// and non-finite inputs give meaningless finite values.
#[inline(always)]
pub fn fast_ln(x: f64) -> f64 {
    let ix = x
        .to_bits()
        .wrapping_add(0x3ff0_0000_0000_0000_u64.wrapping_sub(0x3fe6_a09e_667f_3bcd));
    let k = f64::from_bits((ix >> 52) | 0x4330_0000_0000_0000) - 4_503_599_627_370_496.0 - 1023.0;
    let m = f64::from_bits((ix & 0x000f_ffff_ffff_ffff).wrapping_add(0x3fe6_a09e_667f_3bcd));
    let s = (m - 1.0) / (m + 1.0);
    let z = s * s;
    let z2 = z * z;
    let z4 = z2 * z2;
    let q01 = 1.0 + z * (1.0 / 3.0);
    let q23 = 1.0 / 5.0 + z * (1.0 / 7.0);
    let q45 = 1.0 / 9.0 + z * (1.0 / 11.0);
    let q67 = 1.0 / 13.0 + z * (1.0 / 15.0);
    let q03 = q01 + q23 * z2;
    let q47 = q45 + q67 * z2;
    let p = q03 + q47 * z4 + (1.0 / 17.0) * z4 * z4;
    k * LN2_HI + (2.0 * s * p + k * LN2_LO)
}

/// `exp(-x^δ)` for `x >= 0` with the kernel's functions and clamps.
#[inline]
pub(crate) fn stribeck_decay(x: f64, delta: f64) -> f64 {
    let e = (delta * fast_ln(x)).clamp(-50.0, 4.0);
    fast_exp(-fast_exp(e))
}

/// The rigid body's coefficients, prepared for the kernel:
/// `J dw/dt = u - offset - Tf(w)`,
/// `Tf(w) = [Tc± + (Ts± - Tc±) exp(-(|w|/ws)^δ)] sgn(w) + B± w`, `sgn(0) = 0`
/// (`+` for `w > 0`, `-` for `w < 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Coefs {
    pub inv_j: f64,
    pub offset: f64,
    pub tc_pos: f64,
    pub drop_pos: f64,
    pub bv_pos: f64,
    pub tc_neg: f64,
    pub drop_neg: f64,
    pub bv_neg: f64,
    pub inv_ws: f64,
    pub exponent: f64,
    /// Whether the Stribeck term is evaluated at all (both drops zero: no).
    pub stribeck: bool,
}

impl Coefs {
    fn asymmetric(&self) -> bool {
        self.tc_pos.to_bits() != self.tc_neg.to_bits()
            || self.bv_pos.to_bits() != self.bv_neg.to_bits()
            || self.drop_pos.to_bits() != self.drop_neg.to_bits()
    }
}

/// Coefficients per lane (lanes may hold different parameter sets).
#[derive(Debug, Clone, Copy)]
struct LaneCoefs {
    inv_j: [f64; LANES],
    offset: [f64; LANES],
    tc_pos: [f64; LANES],
    drop_pos: [f64; LANES],
    bv_pos: [f64; LANES],
    tc_neg: [f64; LANES],
    drop_neg: [f64; LANES],
    bv_neg: [f64; LANES],
    inv_ws: [f64; LANES],
    exponent: [f64; LANES],
}

impl LaneCoefs {
    fn broadcast(c: &Coefs) -> Self {
        LaneCoefs {
            inv_j: [c.inv_j; LANES],
            offset: [c.offset; LANES],
            tc_pos: [c.tc_pos; LANES],
            drop_pos: [c.drop_pos; LANES],
            bv_pos: [c.bv_pos; LANES],
            tc_neg: [c.tc_neg; LANES],
            drop_neg: [c.drop_neg; LANES],
            bv_neg: [c.bv_neg; LANES],
            inv_ws: [c.inv_ws; LANES],
            exponent: [c.exponent; LANES],
        }
    }

    fn set(&mut self, l: usize, c: &Coefs) {
        self.inv_j[l] = c.inv_j;
        self.offset[l] = c.offset;
        self.tc_pos[l] = c.tc_pos;
        self.drop_pos[l] = c.drop_pos;
        self.bv_pos[l] = c.bv_pos;
        self.tc_neg[l] = c.tc_neg;
        self.drop_neg[l] = c.drop_neg;
        self.bv_neg[l] = c.bv_neg;
        self.inv_ws[l] = c.inv_ws;
        self.exponent[l] = c.exponent;
    }
}

/// One segment: start from `w0` at sample `start`, integrate `periods`
/// periods, score the samples `start + 1 ..= start + periods` (and `start`
/// itself if `score_start`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Segment {
    pub start: usize,
    pub periods: usize,
    pub w0: f64,
    pub score_start: bool,
}

/// Lanes packed with segments: inputs per period and lane.
#[derive(Debug, Clone)]
struct Group {
    count: usize,
    periods: usize,
    w0: [f64; LANES],
    /// Segment index of each lane.
    segment: [usize; LANES],
    /// Torque per period and lane.
    u: Vec<[f64; LANES]>,
    /// Measured rate at the end of each period, per lane.
    y: Vec<[f64; LANES]>,
}

impl Group {
    fn pack(u: &[f64], y: &[f64], segments: &[Segment], ids: &[usize]) -> Group {
        let periods = ids.iter().map(|&j| segments[j].periods).max().unwrap_or(0);
        let mut g = Group {
            count: ids.len(),
            periods,
            w0: [0.0; LANES],
            segment: [0; LANES],
            u: vec![[0.0; LANES]; periods],
            y: vec![[0.0; LANES]; periods],
        };
        for (l, &j) in ids.iter().enumerate() {
            let s = &segments[j];
            g.w0[l] = s.w0;
            g.segment[l] = j;
            for p in 0..s.periods {
                g.u[p][l] = u.get(s.start + p).copied().unwrap_or(0.0);
                g.y[p][l] = y.get(s.start + p + 1).copied().unwrap_or(0.0);
            }
        }
        g
    }
}

/// A record cut into segments and packed into lane groups.
#[derive(Debug, Clone)]
pub(crate) struct Kernel {
    groups: Vec<Group>,
    segments: Vec<Segment>,
    u: Vec<f64>,
    y: Vec<f64>,
    scored: usize,
    ts: f64,
    substeps: usize,
}

impl Kernel {
    /// Packs `segments` of the record (`u` torque per period, `y` measured
    /// rate per sample). Segments must lie inside the record.
    pub fn new(u: &[f64], y: &[f64], segments: &[Segment], ts: f64, substeps: usize) -> Self {
        let ids: Vec<usize> = (0..segments.len()).collect();
        let groups = ids
            .chunks(LANES)
            .map(|c| Group::pack(u, y, segments, c))
            .collect();
        let scored = segments
            .iter()
            .map(|s| s.periods + usize::from(s.score_start))
            .sum();
        Kernel {
            groups,
            segments: segments.to_vec(),
            u: u.to_vec(),
            y: y.to_vec(),
            scored,
            ts,
            substeps: substeps.max(1),
        }
    }

    /// Number of samples of the record (length of the residual vector).
    pub fn samples(&self) -> usize {
        self.y.len()
    }

    /// Number of scored samples.
    pub fn scored(&self) -> usize {
        self.scored
    }

    /// Writes lane `l` of an integrated group into `out` (residuals at the
    /// segment's samples).
    fn scatter(&self, g: &Group, e: &[[f64; LANES]], l: usize, out: &mut [f64]) {
        let s = &self.segments[g.segment[l]];
        if s.score_start
            && let Some(o) = out.get_mut(s.start)
        {
            *o = g.w0[l] - self.y.get(s.start).copied().unwrap_or(0.0);
        }
        for (p, ep) in e.iter().enumerate().take(s.periods) {
            if let Some(o) = out.get_mut(s.start + p + 1) {
                *o = ep[l];
            }
        }
    }

    /// Writes the residual `model - measured` of every scored sample at its
    /// sample index in `out` (length [`samples`](Self::samples)); unscored
    /// samples get 0. Groups run in parallel; the output is identical for
    /// any thread count.
    pub fn residuals(&self, c: &Coefs, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        let lc = LaneCoefs::broadcast(c);
        let (s, a) = (c.stribeck, c.asymmetric());
        let parts: Vec<Vec<[f64; LANES]>> = self
            .groups
            .par_iter()
            .map(|g| self.integrate(g, &lc, s, a))
            .collect();
        for (g, e) in self.groups.iter().zip(&parts) {
            for l in 0..g.count {
                self.scatter(g, e, l, out);
            }
        }
    }

    /// The residuals of several parameter sets in one batched pass: every
    /// (parameter set, segment) pair is a lane, so a few segments times many
    /// candidates fill the lanes that one candidate would leave idle.
    pub fn residuals_many(&self, cs: &[Coefs]) -> Vec<Vec<f64>> {
        let tasks: Vec<(usize, usize)> = (0..cs.len())
            .flat_map(|c| (0..self.segments.len()).map(move |j| (c, j)))
            .collect();
        let s = cs.iter().any(|c| c.stribeck);
        let a = cs.iter().any(Coefs::asymmetric);
        let parts: Vec<(Group, Vec<usize>, Vec<[f64; LANES]>)> = tasks
            .par_chunks(LANES)
            .map(|chunk| {
                let ids: Vec<usize> = chunk.iter().map(|t| t.1).collect();
                let g = Group::pack(&self.u, &self.y, &self.segments, &ids);
                let mut lc = LaneCoefs::broadcast(&cs[chunk[0].0]);
                for (l, t) in chunk.iter().enumerate() {
                    lc.set(l, &cs[t.0]);
                }
                let e = self.integrate(&g, &lc, s, a);
                (g, chunk.iter().map(|t| t.0).collect(), e)
            })
            .collect();
        let mut out = vec![vec![0.0; self.samples()]; cs.len()];
        for (g, owners, e) in &parts {
            for (l, &c) in owners.iter().enumerate() {
                self.scatter(g, e, l, &mut out[c]);
            }
        }
        out
    }

    fn integrate(&self, g: &Group, c: &LaneCoefs, stribeck: bool, asym: bool) -> Vec<[f64; LANES]> {
        match (stribeck, asym) {
            (true, false) => group_versioned::<true, false>(self, g, c),
            (true, true) => group_versioned::<true, true>(self, g, c),
            (false, false) => group_versioned::<false, false>(self, g, c),
            (false, true) => group_versioned::<false, true>(self, g, c),
        }
    }

    /// Integrates one group; returns the residual per period and lane.
    #[inline(always)]
    fn group<const STRIBECK: bool, const ASYM: bool>(
        &self,
        g: &Group,
        c: &LaneCoefs,
    ) -> Vec<[f64; LANES]> {
        let h = self.ts / self.substeps as f64;
        let (h2, h6) = (0.5 * h, h / 6.0);
        let mut w = g.w0;
        let mut out = vec![[0.0; LANES]; g.periods];
        let (mut k1, mut k2, mut k3, mut k4) =
            ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
        let mut tmp = [0.0; LANES];
        let mut base = [0.0; LANES];
        for (p, o) in out.iter_mut().enumerate() {
            for l in 0..LANES {
                base[l] = (g.u[p][l] - c.offset[l]) * c.inv_j[l];
            }
            for _ in 0..self.substeps {
                accel::<STRIBECK, ASYM>(&w, c, &base, &mut k1);
                for l in 0..LANES {
                    tmp[l] = w[l] + h2 * k1[l];
                }
                accel::<STRIBECK, ASYM>(&tmp, c, &base, &mut k2);
                for l in 0..LANES {
                    tmp[l] = w[l] + h2 * k2[l];
                }
                accel::<STRIBECK, ASYM>(&tmp, c, &base, &mut k3);
                for l in 0..LANES {
                    tmp[l] = w[l] + h * k3[l];
                }
                accel::<STRIBECK, ASYM>(&tmp, c, &base, &mut k4);
                for l in 0..LANES {
                    w[l] += h6 * (k1[l] + 2.0 * k2[l] + 2.0 * k3[l] + k4[l]);
                }
            }
            for l in 0..LANES {
                o[l] = w[l] - g.y[p][l];
            }
        }
        out
    }
}

/// [`Kernel::group`], compiled twice: for the baseline x86-64 and for
/// x86-64 with AVX2 (four lanes per instruction instead of two), the one the
/// processor supports chosen at run time. No FMA: the compiler does not
/// contract `a * b + c` without it, so both versions round alike and a fit
/// gives the same bits on any x86-64 machine.
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
fn group_versioned<const STRIBECK: bool, const ASYM: bool>(
    kernel: &Kernel,
    g: &Group,
    c: &LaneCoefs,
) -> Vec<[f64; LANES]> {
    kernel.group::<STRIBECK, ASYM>(g, c)
}

/// `dw/dt` for every lane: `base - Tf(w)/J`, `base = (u - offset)/J`.
/// `ASYM`: direction-dependent levels (a select per lane).
#[inline(always)]
fn accel<const STRIBECK: bool, const ASYM: bool>(
    w: &[f64; LANES],
    c: &LaneCoefs,
    base: &[f64; LANES],
    out: &mut [f64; LANES],
) {
    for l in 0..LANES {
        let wl = w[l];
        let pos = wl > 0.0;
        let (tc, bv, drop) = if ASYM {
            (
                if pos { c.tc_pos[l] } else { c.tc_neg[l] },
                if pos { c.bv_pos[l] } else { c.bv_neg[l] },
                if pos { c.drop_pos[l] } else { c.drop_neg[l] },
            )
        } else {
            (c.tc_pos[l], c.bv_pos[l], c.drop_pos[l])
        };
        let mut g = tc;
        if STRIBECK {
            // (|w|/ws)^δ clamped to [e^-50, e^4]: below, exp(-p) rounds to
            // 1 anyway; above, the Stribeck term is under 2e-24 of the drop
            // (below half an ulp of any Coulomb level over 1e-8). The clamp
            // keeps every intermediate a normal number: subnormals (at rest,
            // w = 0, ln 0 ≈ -709) cost a microcode assist per operation.
            let e = (c.exponent[l] * fast_ln(wl.abs() * c.inv_ws[l])).clamp(-50.0, 4.0);
            let p = fast_exp(e);
            g += drop * fast_exp(-p);
        }
        let s = ispkit_core::math::signum0(wl);
        out[l] = base[l] - (s * g + bv * wl) * c.inv_j[l];
    }
}

/// One classic fourth-order Runge–Kutta step of `w' = f(w)` over `h`.
pub(crate) fn rk4_step(f: impl Fn(f64) -> f64, w: f64, h: f64) -> f64 {
    let k1 = f(w);
    let k2 = f(w + 0.5 * h * k1);
    let k3 = f(w + 0.5 * h * k2);
    let k4 = f(w + h * k3);
    w + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
}

/// The same model with the platform's `powf` and `exp`, one segment at a
/// time, literally as IDENT-1 states it: the reference the kernel is tested
/// against.
#[cfg(test)]
pub(crate) fn reference_residuals(
    c: &Coefs,
    u: &[f64],
    y: &[f64],
    segments: &[Segment],
    ts: f64,
    substeps: usize,
) -> Vec<f64> {
    let mut out = vec![0.0; y.len()];
    let tf = |w: f64| {
        let (tc, drop, bv) = if w > 0.0 {
            (c.tc_pos, c.drop_pos, c.bv_pos)
        } else {
            (c.tc_neg, c.drop_neg, c.bv_neg)
        };
        let s = ispkit_core::math::signum0(w);
        (tc + drop * (-(w.abs() * c.inv_ws).powf(c.exponent)).exp()) * s + bv * w
    };
    let h = ts / substeps as f64;
    for s in segments {
        let mut w = s.w0;
        if s.score_start {
            out[s.start] = w - y[s.start];
        }
        for p in 0..s.periods {
            let k = s.start + p;
            let f = |w: f64| ((u[k] - c.offset) - tf(w)) * c.inv_j;
            for _ in 0..substeps {
                w = rk4_step(f, w, h);
            }
            out[k + 1] = w - y[k + 1];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_against_the_platform() {
        // Table of vectors, tolerance on |relative error|.
        let table = [
            (0.0, 1.0),
            (1.0, std::f64::consts::E),
            (-1.0, 0.367_879_441_171_442_33),
            (0.5, 1.648_721_270_700_128_2),
            (-745.0, 3.0e-308), // clamped to -708
            (700.0, 1.014_232_054_735_004_4e304),
        ];
        for (x, want) in table {
            let got = fast_exp(x);
            if x < -708.0 {
                assert!(got > 0.0 && got < 1e-300);
            } else {
                assert!(
                    ((got - want) / want).abs() < 1e-15,
                    "exp({x}) = {got}, want {want}"
                );
            }
        }
        let mut worst: f64 = 0.0;
        for i in 0..200_001 {
            let x = -708.0 + 1417.0 * i as f64 / 200_000.0;
            let e = ((fast_exp(x) - x.exp()) / x.exp()).abs();
            worst = worst.max(e);
        }
        assert!(worst < 1e-15, "{worst}");
        assert!(fast_exp(f64::NAN).is_nan());
    }

    #[test]
    fn fast_ln_against_the_platform() {
        let table = [
            (1.0, 0.0),
            (std::f64::consts::E, 1.0),
            (0.5, -std::f64::consts::LN_2),
            (1e-300, -690.775_527_898_213_7),
            (1e300, 690.775_527_898_213_7),
        ];
        for (x, want) in table {
            assert!(
                (fast_ln(x) - want).abs() < 2e-15 * want.abs().max(1.0),
                "ln({x})"
            );
        }
        let mut worst: f64 = 0.0;
        let mut x = 1e-300;
        while x < 1e300 {
            let e = (fast_ln(x) - x.ln()).abs() / x.ln().abs().max(1.0);
            worst = worst.max(e);
            x *= 1.000_37;
        }
        assert!(worst < 2e-15, "{worst}");
        assert!(fast_ln(0.0).is_finite() && fast_ln(0.0) < -700.0);
    }

    fn cb1() -> Coefs {
        Coefs {
            inv_j: 1.0 / 0.05,
            offset: 0.0,
            tc_pos: 0.04,
            drop_pos: 0.02,
            bv_pos: 0.02,
            tc_neg: 0.04,
            drop_neg: 0.02,
            bv_neg: 0.02,
            inv_ws: 100.0,
            exponent: 2.0,
            stribeck: true,
        }
    }

    #[test]
    fn kernel_equals_the_scalar_reference() {
        // A torque record that sticks and slips: 2000 samples, segments of 37.
        let n = 2000;
        let u: Vec<f64> = (0..n)
            .map(|k| 0.08 * (k as f64 * 0.004).sin() + 0.01)
            .collect();
        let y: Vec<f64> = (0..n).map(|k| 0.02 * (k as f64 * 0.004).cos()).collect();
        let mut segs = Vec::new();
        let mut s = 0;
        while s < n {
            let periods = 36.min(n - 1 - s);
            segs.push(Segment {
                start: s,
                periods,
                w0: if s == 0 { 0.0 } else { y[s] },
                score_start: s == 0,
            });
            s += 37;
        }
        for c in [
            cb1(),
            Coefs {
                stribeck: false,
                drop_pos: 0.0,
                drop_neg: 0.0,
                ..cb1()
            },
            Coefs {
                tc_neg: 0.03,
                drop_neg: 0.05,
                bv_neg: 0.01,
                exponent: 0.7,
                offset: 0.003,
                ..cb1()
            },
        ] {
            let k = Kernel::new(&u, &y, &segs, 1e-3, 10);
            let mut fast = vec![0.0; n];
            k.residuals(&c, &mut fast);
            let slow = reference_residuals(&c, &u, &y, &segs, 1e-3, 10);
            let ssr_f: f64 = fast.iter().map(|v| v * v).sum();
            let ssr_s: f64 = slow.iter().map(|v| v * v).sum();
            assert!(((ssr_f - ssr_s) / ssr_s).abs() < 1e-9, "{ssr_f} vs {ssr_s}");
            assert_eq!(k.scored(), n - segs.len() + 1);
        }
    }
}
