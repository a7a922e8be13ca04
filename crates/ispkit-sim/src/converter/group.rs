//! Converters advanced in lock-step over a substep, side by side in the
//! lanes of the vector unit, each with exactly its own arithmetic.

use ispkit_core::math::RAD_PER_DEG;

use super::tracking::{
    DEG_PER_RAD, DETECTOR_SERIES_BOUND, ROUND_MAGIC, ROUND_MAGIC_BOUND, detector, round_count,
};
use super::{Converter, ConverterConfig};

/// Most converters a [`ConverterGroup`] steps in lock-step (the IAG and OAG
/// converters of a campaign's batch of eight lanes).
pub const GROUP_CAPACITY: usize = 16;

/// Converters advanced together over one integration substep: each gets
/// exactly the arithmetic of its own [`Converter::advance`] (the same
/// operations in the same order, so bitwise the same state), but their
/// internal steps run in lock-step, the group's converters side by side in
/// the lanes of the vector unit. One converter's loop is a chain of
/// dependent operations (detector, integrator, accumulator, counter, and
/// back to the detector) that leaves the processor waiting on each result;
/// side by side the chains overlap.
///
/// [`ConverterGroup::push`] takes a converter with its substep's inputs (the
/// arguments of [`Converter::advance`]); the group runs when it holds
/// [`GROUP_CAPACITY`] converters and when it is dropped (or
/// [`ConverterGroup::run`]). A converter whose internal step count differs
/// from the group's first is advanced on its own at once.
#[derive(Debug)]
pub struct ConverterGroup<'a> {
    slots: [Option<&'a mut Converter>; GROUP_CAPACITY],
    /// `(theta_start_rad, theta_end_rad, z)` of each slot.
    inputs: [[f64; 3]; GROUP_CAPACITY],
    len: usize,
    steps: u32,
}

impl Default for ConverterGroup<'_> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'a> ConverterGroup<'a> {
    /// An empty group.
    pub fn new() -> Self {
        ConverterGroup {
            slots: [const { None }; GROUP_CAPACITY],
            inputs: [[0.0; 3]; GROUP_CAPACITY],
            len: 0,
            steps: 0,
        }
    }

    /// Adds `converter` with the arguments of its [`Converter::advance`].
    #[inline]
    pub fn push(
        &mut self,
        converter: &'a mut Converter,
        theta_start_rad: f64,
        theta_end_rad: f64,
        z: f64,
    ) {
        let steps = converter.config.steps;
        if self.len > 0 && steps != self.steps {
            converter.advance(theta_start_rad, theta_end_rad, z);
            return;
        }
        self.steps = steps;
        if let (Some(slot), Some(inp)) =
            (self.slots.get_mut(self.len), self.inputs.get_mut(self.len))
        {
            *slot = Some(converter);
            *inp = [theta_start_rad, theta_end_rad, z];
            self.len += 1;
        }
        if self.len == GROUP_CAPACITY {
            self.run();
        }
    }

    /// Advances the converters held and empties the group.
    pub fn run(&mut self) {
        let len = self.len;
        self.len = 0;
        match len {
            0 => {}
            1 => {
                if let Some(c) = self.slots[0].take() {
                    let [a, b, z] = self.inputs[0];
                    c.advance(a, b, z);
                }
            }
            2 => self.run_n::<2>(len),
            3 | 4 => self.run_n::<4>(len),
            5..=8 => self.run_n::<8>(len),
            _ => self.run_n::<GROUP_CAPACITY>(len),
        }
    }

    /// Gathers the first `len` (at most `N`) converters into a
    /// [`LockStep`] of `N` chains (the rest padded with still copies of the
    /// first), runs it, and writes back the chains whose inputs and results
    /// are finite.
    // Chain `i` is element `i` of a dozen arrays at once.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn run_n<const N: usize>(&mut self, len: usize) {
        let mut g = LockStep::<N>::default();
        let mut valid = [false; N];
        let mut pad: Option<ConverterConfig> = None;
        for i in 0..N {
            let (cfg, state, inp) = match self.slots.get(i).and_then(|s| s.as_deref()) {
                Some(c) if i < len => (c.config, Some((c.phi, c.phi_q, c.v)), self.inputs[i]),
                _ => match pad {
                    Some(cfg) => (cfg, None, [0.0; 3]),
                    None => return,
                },
            };
            pad.get_or_insert(cfg);
            let e0 = cfg.n * inp[0] / RAD_PER_DEG;
            let e1 = cfg.n * inp[1] / RAD_PER_DEG;
            let noise = if cfg.held_noise > 0.0 {
                cfg.held_noise * inp[2]
            } else {
                0.0
            };
            g.ki_t[i] = cfg.ki * cfg.t * DEG_PER_RAD;
            g.kp_t[i] = cfg.kp * cfg.t * DEG_PER_RAD;
            g.t[i] = cfg.t;
            g.lsb[i] = cfg.lsb;
            g.inv_lsb[i] = cfg.inv_lsb;
            g.max_rate[i] = cfg.max_rate;
            match state {
                Some((phi, phi_q, v)) if e0.is_finite() && e1.is_finite() && noise.is_finite() => {
                    valid[i] = true;
                    g.e0[i] = e0;
                    g.d[i] = (e1 - e0) * cfg.inv_steps;
                    g.noise[i] = noise;
                    (g.phi[i], g.phi_q[i], g.v[i]) = (phi, phi_q, v);
                }
                // A padding chain, or one whose inputs are not finite (its
                // state is left unchanged): still at zero.
                _ => {}
            }
        }
        g.run(self.steps);
        for (i, slot) in self.slots.iter_mut().take(len).enumerate() {
            if let Some(c) = slot.take()
                && valid[i]
                && g.phi[i].is_finite()
                && g.phi_q[i].is_finite()
                && g.v[i].is_finite()
            {
                (c.phi, c.phi_q, c.v) = (g.phi[i], g.phi_q[i], g.v[i]);
            }
        }
    }
}

impl Drop for ConverterGroup<'_> {
    fn drop(&mut self) {
        self.run();
    }
}

/// `N` converter loops as arrays, chain `i` in element `i` of each.
#[derive(Debug, Clone, Copy)]
struct LockStep<const N: usize> {
    e0: [f64; N],
    d: [f64; N],
    noise: [f64; N],
    phi: [f64; N],
    phi_q: [f64; N],
    v: [f64; N],
    ki_t: [f64; N],
    kp_t: [f64; N],
    t: [f64; N],
    lsb: [f64; N],
    inv_lsb: [f64; N],
    max_rate: [f64; N],
}

impl<const N: usize> Default for LockStep<N> {
    fn default() -> Self {
        let z = [0.0; N];
        LockStep {
            e0: z,
            d: z,
            noise: z,
            phi: z,
            phi_q: z,
            v: z,
            ki_t: z,
            kp_t: z,
            t: z,
            lsb: [1.0; N],
            inv_lsb: [1.0; N],
            max_rate: [1.0; N],
        }
    }
}

impl<const N: usize> LockStep<N> {
    /// `steps` internal steps of every chain.
    fn run(&mut self, steps: u32) {
        lock_step(self, steps);
    }
}

/// The loop of [`Converter::advance`] on `N` chains side by side, compiled
/// for the baseline x86-64 and for AVX2 (no FMA: `a * b + c` rounds twice
/// in both, as in [`Converter::advance`]). Every element sees the scalar
/// loop's operations in its order; the detector's and the counter's rare
/// branches (a large phase error, a counter beyond `2^51` LSB) are taken
/// for the whole step when any chain needs them, each chain then choosing
/// its own result as the scalar code does.
// Chain `i` is element `i` of every array (the form the compiler
// vectorizes); a NaN must take the fallbacks, as in `detector` and
// `round_count`, hence `!(a < b)` rather than `a >= b`.
#[allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
fn lock_step<const N: usize>(g: &mut LockStep<N>, steps: u32) {
    for j in 0..steps {
        let jf = f64::from(j);
        let mut x = [0.0; N];
        let mut s = [0.0; N];
        let mut large = false;
        for i in 0..N {
            let theta = g.e0[i] + g.d[i] * jf + g.noise[i];
            x[i] = (theta - g.phi_q[i]) * RAD_PER_DEG;
            large |= !(x[i].abs() < DETECTOR_SERIES_BOUND);
            let x2 = x[i] * x[i];
            s[i] = x[i] * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0));
        }
        if large {
            for i in 0..N {
                s[i] = detector(x[i]);
            }
        }
        let mut far = false;
        for i in 0..N {
            let v = g.v[i] + g.ki_t[i] * s[i];
            // `clamp` as a pair of selections (NaN passes, as with `clamp`).
            let v = if v < -g.max_rate[i] {
                -g.max_rate[i]
            } else {
                v
            };
            let v = if v > g.max_rate[i] { g.max_rate[i] } else { v };
            g.v[i] = v;
            g.phi[i] += g.t[i] * v + g.kp_t[i] * s[i];
            let q = g.phi[i] * g.inv_lsb[i];
            far |= !(q.abs() < ROUND_MAGIC_BOUND);
            x[i] = q;
            g.phi_q[i] = g.lsb[i] * ((q + ROUND_MAGIC) - ROUND_MAGIC);
        }
        if far {
            for i in 0..N {
                g.phi_q[i] = g.lsb[i] * round_count(x[i]);
            }
        }
    }
}
