//! One sine in SI units, evaluated exactly at the start of a period and
//! advanced to the RK4 stage times by a rotation.

use std::f64::consts::TAU;

use ispkit_core::math::{cos, sin};

/// A sine in SI units with cached rotations for one half step.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Sine {
    /// rad/s
    pub(super) amplitude: f64,
    /// rad/s
    pub(super) omega: f64,
    /// rad
    pub(super) phase: f64,
    /// `to_bits` of the half step the rotations below are for.
    pub(super) rot_bits: u64,
    pub(super) rot_cos: f64,
    pub(super) rot_sin: f64,
    /// `[cos(j d), sin(j d)]`, `d = omega half_step`, for the stages `j` of
    /// a period: each stage is then one rotation from the anchor, not `j`.
    pub(super) stages: Vec<[f64; 2]>,
}

impl Sine {
    pub(super) fn new(amplitude: f64, omega: f64, phase: f64) -> Self {
        Sine {
            amplitude,
            omega,
            phase,
            rot_bits: f64::NAN.to_bits(),
            rot_cos: f64::NAN,
            rot_sin: f64::NAN,
            stages: Vec::new(),
        }
    }

    #[inline]
    pub(super) fn value(&self, t: f64) -> f64 {
        self.amplitude * sin(self.omega * t + self.phase)
    }

    /// `∫_0^t value`.
    pub(super) fn integral(&self, t: f64) -> f64 {
        if self.omega == 0.0 {
            self.amplitude * sin(self.phase) * t
        } else {
            self.amplitude * (cos(self.phase) - cos(self.omega * t + self.phase)) / self.omega
        }
    }

    /// Adds `d` (rad) to the phase, kept in `[0, 2π)` so that `omega t + phase`
    /// loses no more digits than `omega t` does.
    pub(super) fn advance(&mut self, d: f64) {
        self.phase = (self.phase + d).rem_euclid(TAU);
    }

    pub(super) fn prepare(&mut self, half_step: f64, stages: usize) {
        let d = self.omega * half_step;
        self.rot_bits = half_step.to_bits();
        self.rot_cos = cos(d);
        self.rot_sin = sin(d);
        self.stages = (0..stages)
            .map(|j| {
                let a = j as f64 * d;
                [cos(a), sin(a)]
            })
            .collect();
    }

    /// The stage rotations for `n` stages `half_step` apart, if prepared.
    #[inline]
    pub(super) fn stage_rotations(&self, half_step: f64, n: usize) -> Option<&[[f64; 2]]> {
        if half_step.to_bits() == self.rot_bits {
            self.stages.get(..n)
        } else {
            None
        }
    }

    #[inline]
    pub(super) fn rotation(&self, half_step: f64) -> (f64, f64) {
        if half_step.to_bits() == self.rot_bits {
            (self.rot_cos, self.rot_sin)
        } else {
            let d = self.omega * half_step;
            (cos(d), sin(d))
        }
    }

    /// Writes (or adds, if `add`) `value(t0 + j half_step)` to `rows[j][axis]`.
    #[inline]
    pub(super) fn fill<const N: usize>(
        &self,
        t0: f64,
        half_step: f64,
        rows: &mut [[f64; N]],
        axis: usize,
        add: bool,
    ) {
        let theta = self.omega * t0 + self.phase;
        let (mut s, mut c) = (sin(theta), cos(theta));
        let a = self.amplitude;
        let put = |row: &mut [f64; N], v: f64| {
            if add {
                row[axis] += v;
            } else {
                row[axis] = v;
            }
        };
        if let Some(rot) = self.stage_rotations(half_step, rows.len()) {
            for (row, [cj, sj]) in rows.iter_mut().zip(rot) {
                put(row, a * (s * cj + c * sj));
            }
            return;
        }
        let (cd, sd) = self.rotation(half_step);
        for row in rows {
            put(row, a * s);
            let s_next = s * cd + c * sd;
            c = c * cd - s * sd;
            s = s_next;
        }
    }
}
