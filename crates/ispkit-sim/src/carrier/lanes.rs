//! The carrier in `L` SIMD lanes: one shared sine per component, each
//! lane's amplitude and phase as a rotation from it.

use ispkit_core::math::{cos, sin};

use super::{Carrier, Kind, Profile, Sine};

/// One sine of a profile in `L` lanes: the shared sine and, per lane, the
/// amplitude and the rotation from the shared phase to the lane's.
#[derive(Debug, Clone, PartialEq)]
struct SineLanes<const L: usize> {
    base: Sine,
    /// rad/s
    amplitude: [f64; L],
    /// `cos` and `sin` of each lane's phase minus the shared phase.
    cos_offset: [f64; L],
    sin_offset: [f64; L],
    /// Some lane's phase differs from the shared one.
    offset: bool,
}

/// One axis of [`CarrierLanes`].
#[derive(Debug, Clone, PartialEq)]
enum AxisLanes<const L: usize> {
    Zero,
    /// A sine or a multisine, per component.
    Sines(Vec<SineLanes<L>>),
    /// A record: each lane's own (shifted, scaled) profile.
    PerLane(Vec<Profile>),
}

impl<const L: usize> AxisLanes<L> {
    fn new(base: &Profile, lanes: &[&Profile; L]) -> Self {
        let sines = |b: &[Sine], lane_sines: &[&[Sine]; L]| {
            b.iter()
                .enumerate()
                .map(|(i, base)| {
                    let mut s = SineLanes {
                        base: base.clone(),
                        amplitude: [0.0; L],
                        cos_offset: [1.0; L],
                        sin_offset: [0.0; L],
                        offset: false,
                    };
                    for (l, lane) in lane_sines.iter().enumerate() {
                        let (amplitude, phase) = lane
                            .get(i)
                            .map_or((0.0, base.phase), |x| (x.amplitude, x.phase));
                        let d = phase - base.phase;
                        s.amplitude[l] = amplitude;
                        if d != 0.0 {
                            s.offset = true;
                            s.cos_offset[l] = cos(d);
                            s.sin_offset[l] = sin(d);
                        }
                    }
                    s
                })
                .collect()
        };
        fn as_sines(p: &Profile) -> Option<&[Sine]> {
            match &p.kind {
                Kind::Sine(s) => Some(core::slice::from_ref(s)),
                Kind::Multisine(v) => Some(v),
                Kind::Zero | Kind::Recorded(_) => None,
            }
        }
        match (&base.kind, as_sines(base)) {
            (Kind::Zero, _) => AxisLanes::Zero,
            (_, Some(b)) => {
                let lane_sines = lanes.map(|p| as_sines(p).unwrap_or(&[]));
                AxisLanes::Sines(sines(b, &lane_sines))
            }
            _ => AxisLanes::PerLane(lanes.iter().map(|p| (*p).clone()).collect()),
        }
    }

    /// Writes `out[j][l]` = lane `l`'s rate at `t0 + j half_step`.
    #[inline]
    fn fill(&self, t0: f64, half_step: f64, out: &mut [[f64; L]]) {
        match self {
            AxisLanes::Zero => {
                for row in out {
                    *row = [0.0; L];
                }
            }
            AxisLanes::Sines(v) => {
                for (i, s) in v.iter().enumerate() {
                    s.fill(t0, half_step, out, i > 0);
                }
            }
            AxisLanes::PerLane(p) => {
                for (l, p) in p.iter().enumerate() {
                    p.fill_rows(t0, half_step, out, l);
                }
            }
        }
    }
}

impl<const L: usize> SineLanes<L> {
    /// As [`Sine::fill`], the shared sine turned to each lane's phase:
    /// `A_l sin(x + d_l) = A_l (sin x cos d_l + cos x sin d_l)`. Without phase
    /// offsets each lane is bitwise a run of its own.
    #[inline]
    fn fill(&self, t0: f64, half_step: f64, rows: &mut [[f64; L]], add: bool) {
        let b = &self.base;
        let theta = b.omega * t0 + b.phase;
        let (s0, c0) = (sin(theta), cos(theta));
        if let Some(rot) = b.stage_rotations(half_step, rows.len()) {
            for (row, [cj, sj]) in rows.iter_mut().zip(rot) {
                let s = s0 * cj + c0 * sj;
                let c = if self.offset { c0 * cj - s0 * sj } else { 0.0 };
                self.put(row, s, c, add);
            }
            return;
        }
        let (mut s, mut c) = (s0, c0);
        let (cd, sd) = b.rotation(half_step);
        for row in rows {
            self.put(row, s, c, add);
            let s_next = s * cd + c * sd;
            c = c * cd - s * sd;
            s = s_next;
        }
    }

    /// Writes (or adds) `A_l sin(x + d_l)` given `s = sin x`, `c = cos x`.
    #[inline(always)]
    fn put(&self, row: &mut [f64; L], s: f64, c: f64, add: bool) {
        let mut v = self.amplitude;
        if self.offset {
            for ((v, cd), sd) in v.iter_mut().zip(&self.cos_offset).zip(&self.sin_offset) {
                *v *= s * cd + c * sd;
            }
        } else {
            for v in &mut v {
                *v *= s;
            }
        }
        for l in 0..L {
            if add {
                row[l] += v[l];
            } else {
                row[l] = v[l];
            }
        }
    }
}

/// The carrier motions of `L` experiments of one scenario, which differ only
/// by their environment draws (turbulence phase and amplitude), evaluated
/// together: each sine is anchored (`sin`, `cos`) once per period for all
/// lanes and turned to each lane's phase by a rotation fixed for the run.
#[derive(Debug, Clone, PartialEq)]
pub struct CarrierLanes<const L: usize> {
    axes: [AxisLanes<L>; 3],
}

impl<const L: usize> CarrierLanes<L> {
    /// `base` (prepared for the run's half step) and each lane's own carrier,
    /// `lanes[l]`: `base` with a phase offset and an amplitude factor
    /// ([`Carrier::with_phase_offset`], [`Carrier::scaled`]).
    pub fn new(base: &Carrier, lanes: &[Carrier; L]) -> Self {
        CarrierLanes {
            axes: [
                AxisLanes::new(&base.roll, &lanes.each_ref().map(|c| &c.roll)),
                AxisLanes::new(&base.pitch, &lanes.each_ref().map(|c| &c.pitch)),
                AxisLanes::new(&base.yaw, &lanes.each_ref().map(|c| &c.yaw)),
            ],
        }
    }

    /// Whether the roll and pitch rates are zero in every lane.
    pub fn azimuth_only(&self) -> bool {
        matches!(self.axes[0], AxisLanes::Zero) && matches!(self.axes[1], AxisLanes::Zero)
    }

    /// Writes the rates of each lane at the stage times `t0 + j half_step`,
    /// `[stage][lane]`, rad/s, about x (`roll`), y (`pitch`) and z (`yaw`), as
    /// [`Carrier::fill_stages`] does for one run. Never allocates.
    pub fn fill_stages(
        &self,
        t0: f64,
        half_step: f64,
        roll: &mut [[f64; L]],
        pitch: &mut [[f64; L]],
        yaw: &mut [[f64; L]],
    ) {
        self.fill_axes(t0, half_step, [roll, pitch, yaw], true);
    }

    /// As [`CarrierLanes::fill_stages`], but the rows of an axis that is zero
    /// throughout are left as they are: for buffers that a first
    /// `fill_stages` (or their allocation) has zeroed, the same result
    /// without rewriting the zeros every period.
    pub fn fill_moving_stages(
        &self,
        t0: f64,
        half_step: f64,
        roll: &mut [[f64; L]],
        pitch: &mut [[f64; L]],
        yaw: &mut [[f64; L]],
    ) {
        self.fill_axes(t0, half_step, [roll, pitch, yaw], false);
    }

    /// Writes each axis's rates at the stage times `t0 + j half_step` into
    /// its rows (`[roll, pitch, yaw]`). An axis that is zero throughout is
    /// written (all 0) only with `write_zero_axes`; otherwise its rows are left as
    /// they are.
    #[inline]
    fn fill_axes(
        &self,
        t0: f64,
        half_step: f64,
        rows: [&mut [[f64; L]]; 3],
        write_zero_axes: bool,
    ) {
        for (axis, rows) in self.axes.iter().zip(rows) {
            if write_zero_axes || !matches!(axis, AxisLanes::Zero) {
                axis.fill(t0, half_step, rows);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::carrier::fixtures::pitching_and_yawing;

    #[test]
    fn moving_stages_leave_zero_axes_and_equal_a_full_fill() {
        let c = pitching_and_yawing();
        let lanes = [c.with_phase_offset(0.3), c.scaled(1.1)];
        let both = CarrierLanes::new(&c, &lanes);
        let full = |t0: f64| {
            let mut out = [
                vec![[f64::NAN; 2]; 21],
                vec![[f64::NAN; 2]; 21],
                vec![[f64::NAN; 2]; 21],
            ];
            let [x, y, z] = &mut out;
            both.fill_stages(t0, 5e-5, x, y, z);
            out
        };
        let mut moving = [vec![[0.0; 2]; 21], vec![[0.0; 2]; 21], vec![[0.0; 2]; 21]];
        // A marker in the zero axis: it is not rewritten.
        moving[0][3][1] = 7.0;
        for k in 0..50 {
            let t0 = f64::from(k) * 1e-3;
            let [x, y, z] = &mut moving;
            both.fill_moving_stages(t0, 5e-5, x, y, z);
            let f = full(t0);
            assert_eq!(moving[0][3][1].to_bits(), 7.0f64.to_bits());
            for axis in 1..3 {
                for (a, b) in moving[axis].iter().zip(&f[axis]) {
                    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "axis {axis}");
                }
            }
            assert!(f[0].iter().flatten().all(|v| v.to_bits() == 0));
        }
    }
}
