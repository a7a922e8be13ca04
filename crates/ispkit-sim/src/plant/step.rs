//! The lane step: RK4 over the substeps of a control period, every lane at
//! once, with the friction, motor and bristle terms of the plant.

use ispkit_core::math::exp2_decay;

use super::{
    Friction, LaneInputs, PeriodInputs, PlantConfig, PlantLaneConstants, PlantLanes, PlantState,
    Substep,
};

/// [`PlantConfig::step_lanes`], compiled twice: for the baseline x86-64 and
/// for x86-64 with AVX2 (four lanes per instruction instead of two), the one
/// the processor supports chosen at run time. No FMA: the compiler does not
/// contract `a * b + c` without it, so both versions round alike and a run
/// gives the same bits on any x86-64 machine.
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
fn step_lanes_versioned<const L: usize>(
    plant: &PlantConfig,
    state: &mut PlantLanes<L>,
    c: &PlantLaneConstants<L>,
    v: &[f64; L],
    inp: &LaneInputs<'_, L>,
    on_substep: impl FnMut(&Substep<'_, L>),
) {
    plant.step_dispatch(state, c, v, inp, on_substep);
}

/// Where the integrator reads the carrier rates of stage `j`.
trait StageRates<const L: usize> {
    fn azimuth_only(&self) -> bool;
    fn elevation(&self) -> (f64, f64);
    fn yaw(&self, j: usize) -> [f64; L];
    fn roll_pitch(&self, j: usize) -> ([f64; L], [f64; L]);
}

/// The [`StageRates`] accessors of an input type that holds the period's
/// `azimuth_only`, `sin_elevation` and `cos_elevation` as fields.
macro_rules! stage_geometry {
    () => {
        #[inline(always)]
        fn azimuth_only(&self) -> bool {
            self.azimuth_only
        }
        #[inline(always)]
        fn elevation(&self) -> (f64, f64) {
            (self.sin_elevation, self.cos_elevation)
        }
    };
}

impl StageRates<1> for PeriodInputs<'_> {
    stage_geometry!();
    #[inline(always)]
    fn yaw(&self, j: usize) -> [f64; 1] {
        [self.carrier.get(j).map_or(0.0, |r| r[2])]
    }
    #[inline(always)]
    fn roll_pitch(&self, j: usize) -> ([f64; 1], [f64; 1]) {
        let [x, y, _] = self.carrier.get(j).copied().unwrap_or([0.0; 3]);
        ([x], [y])
    }
}

impl<const L: usize> StageRates<L> for LaneInputs<'_, L> {
    stage_geometry!();
    #[inline(always)]
    fn yaw(&self, j: usize) -> [f64; L] {
        self.yaw.get(j).copied().unwrap_or([0.0; L])
    }
    #[inline(always)]
    fn roll_pitch(&self, j: usize) -> ([f64; L], [f64; L]) {
        (
            self.roll.get(j).copied().unwrap_or([0.0; L]),
            self.pitch.get(j).copied().unwrap_or([0.0; L]),
        )
    }
}

/// Mechanical states of `L` lanes advanced by RK4.
#[derive(Debug, Clone, Copy)]
struct Mech<const L: usize> {
    theta: [f64; L],
    wm: [f64; L],
    wl: [f64; L],
    twist: [f64; L],
    theta_oag: [f64; L],
}

/// One RK4 stage's derivative of `L` lanes. The shaft acceleration is kept
/// affine in the Stribeck exponential `e`: `dwm/dt = p - q e`, so that the
/// next stage's `w2` is one multiply-subtract after `e`, which keeps the
/// integrator's dependency chain (it is latency bound for one run) short.
#[derive(Debug, Clone, Copy)]
struct Derivative<const L: usize> {
    /// `dth2/dt = w2`.
    w2: [f64; L],
    p: [f64; L],
    q: [f64; L],
    e: [f64; L],
    /// `dwl/dt`.
    payload: [f64; L],
    /// `dd/dt`.
    twist: [f64; L],
    /// `dthA/dt`.
    theta_oag: [f64; L],
}

impl<const L: usize> Derivative<L> {
    const ZERO: Self = Derivative {
        w2: [0.0; L],
        p: [0.0; L],
        q: [0.0; L],
        e: [0.0; L],
        payload: [0.0; L],
        twist: [0.0; L],
        theta_oag: [0.0; L],
    };

    #[inline(always)]
    fn shaft(&self, l: usize) -> f64 {
        self.p[l] - self.q[l] * self.e[l]
    }
}

/// What a period's stages share: the elevation, the held drives, the
/// bristle states, and whether the carrier tilts the azimuth axis.
#[derive(Debug, Clone, Copy)]
struct StageCommon<const L: usize> {
    sin_elevation: f64,
    cos_elevation: f64,
    azimuth_only: bool,
    /// Motor torque / shaft inertia, rad/s^2.
    drive: [f64; L],
    /// `drive` minus the friction bias of each half-plane (left, right).
    drive_bias: [[f64; L]; 2],
    bristle: [f64; L],
}

impl<const L: usize> StageCommon<L> {
    #[inline(always)]
    fn set_drive_bias(&mut self, c: &PlantLaneConstants<L>) {
        for h in 0..2 {
            for l in 0..L {
                self.drive_bias[h][l] = self.drive[l] - c.bias[h][l];
            }
        }
    }
}

/// `v` of sub-movement `(w2 < 0, th2 > 0)` in a `SUB_MOVEMENTS` table, by
/// selects (no branches, so that lanes vectorize); the first entry when all
/// four are equal.
#[inline(always)]
fn pick<const L: usize, const SELECT: bool>(
    v: &[[f64; L]; 4],
    l: usize,
    negative: bool,
    right: bool,
) -> f64 {
    if SELECT {
        let [pl, pr, nl, nr] = v;
        let pos = if right { pr[l] } else { pl[l] };
        let neg = if right { nr[l] } else { nl[l] };
        if negative { neg } else { pos }
    } else {
        v[0][l]
    }
}

impl PlantConfig {
    /// The azimuth rate of the IEG, `w_ez`, rad/s, of lane `l` at stage
    /// rates `z` (azimuth) and `(x, y)`. Without `EXTRAS` the terms that are
    /// then exactly zero or one (no follow-up, a level platform, an upright
    /// azimuth axis) are not evaluated; that changes no result.
    #[inline(always)]
    fn carrier_azimuth_lane<const EXTRAS: bool>(
        &self,
        g: (f64, f64, bool),
        z: f64,
        xy: (f64, f64),
        theta: f64,
        theta_oag: f64,
    ) -> f64 {
        if !EXTRAS {
            return z;
        }
        let (sin_el, cos_el, azimuth_only) = g;
        let az = (z + self.follow_up * theta) * cos_el;
        if azimuth_only {
            az
        } else {
            let (s, c) = theta_oag.sin_cos();
            (xy.0 * c + xy.1 * s) * sin_el + az
        }
    }

    /// `2^(shape q)`, the Stribeck exponential of lane `l` at `w2`, for
    /// sub-movement `(negative, right)`.
    #[inline(always)]
    fn stribeck_exponential<const L: usize, const SELECT: bool, const EXTRAS: bool>(
        &self,
        c: &PlantLaneConstants<L>,
        l: usize,
        w2: f64,
        negative: bool,
        right: bool,
    ) -> f64 {
        let mut y = w2 * w2 * pick::<L, SELECT>(&c.shape, l, negative, right);
        if EXTRAS && self.power_law {
            let d = pick::<L, SELECT>(&c.exponent, l, negative, right);
            if d.to_bits() != 2.0f64.to_bits() {
                let u = w2.abs() * pick::<L, SELECT>(&c.inv_ws, l, negative, right);
                y = -u.powf(d) * std::f64::consts::LOG2_E;
            }
        }
        exp2_decay(y)
    }

    /// One RK4 stage of lane `l`: the stage state `m0 + a k` (`k` the
    /// previous stage; the substep start itself when `FIRST`), its carrier
    /// rates, and its derivative, written to `out`. A function of lane `l`
    /// alone, without calls unless `EXTRAS`, so that a loop over the lanes
    /// vectorizes.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn stage_lane<
        const L: usize,
        const RIGID: bool,
        const LUGRE: bool,
        const SELECT: bool,
        const EXTRAS: bool,
        const FIRST: bool,
    >(
        &self,
        c: &PlantLaneConstants<L>,
        s: &StageCommon<L>,
        rates: (f64, f64, f64),
        m0: &Mech<L>,
        a: f64,
        k: &Derivative<L>,
        l: usize,
        out: &mut Derivative<L>,
    ) {
        let (z, x, y) = rates;
        let theta = if FIRST || !(SELECT || EXTRAS) {
            m0.theta[l]
        } else {
            m0.theta[l] + a * k.w2[l]
        };
        let theta_oag = if FIRST || !EXTRAS {
            m0.theta_oag[l]
        } else {
            m0.theta_oag[l] + a * k.theta_oag[l]
        };
        let (wm, wl, twist) = if FIRST || RIGID {
            (m0.wm[l], m0.wl[l], m0.twist[l])
        } else {
            (
                m0.wm[l] + a * k.shaft(l),
                m0.wl[l] + a * k.payload[l],
                m0.twist[l] + a * k.twist[l],
            )
        };
        let geometry = (s.sin_elevation, s.cos_elevation, s.azimuth_only);
        let az = self.carrier_azimuth_lane::<EXTRAS>(geometry, z, (x, y), theta, theta_oag);
        // w2 = wm0 + a (p - q e) - w_ez, arranged as one multiply-subtract after e.
        let w2 = if FIRST {
            m0.wm[l] - az
        } else {
            ((m0.wm[l] - az) + a * k.p[l]) - (a * k.q[l]) * k.e[l]
        };
        let (negative, right) = (w2 < 0.0, theta > 0.0);
        // Drive (minus the bias) minus the position-dependent torques.
        let mut drive_bias = if SELECT && right {
            s.drive_bias[1][l]
        } else {
            s.drive_bias[0][l]
        };
        if EXTRAS {
            drive_bias -= c.cable[l] * theta;
            if self.imbalance != 0.0 {
                drive_bias -= c.imbalance[l] * (theta + self.imbalance_phase).sin();
            }
        }
        let e = self.stribeck_exponential::<L, SELECT, EXTRAS>(c, l, w2, negative, right);
        let coulomb = pick::<L, SELECT>(&c.coulomb, l, negative, right);
        let drop = pick::<L, SELECT>(&c.drop, l, negative, right);
        let viscous = pick::<L, SELECT>(&c.viscous, l, negative, right);
        let (mut p, q) = if LUGRE {
            let g = coulomb + drop * e;
            let z = s.bristle[l];
            let z_rate = w2 - w2.abs() * (self.sigma0_phys() * z / (g * c.inertia[l]));
            let bristles = c.sigma0[l] * z + c.sigma1[l] * z_rate;
            let bristles = if g > 0.0 { bristles } else { 0.0 };
            (drive_bias - (bristles + viscous * w2), 0.0)
        } else {
            // Tf = sgn(w2) (Tc + (Ts - Tc) e) + B w2 + bias, sgn(0) = 0
            // (a NaN w2 gives a NaN torque either way).
            let sgn = if w2 != 0.0 { 1.0f64.copysign(w2) } else { 0.0 };
            (drive_bias - viscous * w2 - sgn * coulomb, sgn * drop)
        };
        if !RIGID {
            let slip = wm - wl;
            let coupling = c.stiffness[l] * twist + c.damping[l] * slip;
            p -= coupling;
            out.payload[l] = coupling * c.payload_ratio[l];
            out.twist[l] = slip;
        }
        if EXTRAS {
            out.theta_oag[l] = self.follow_up * theta;
        }
        out.w2[l] = w2;
        out.p[l] = p;
        out.q[l] = q;
        out.e[l] = e;
    }

    fn sigma0_phys(&self) -> f64 {
        match &self.friction {
            Friction::LuGre(_, b) => b.stiffness(),
            Friction::Static(_) => 0.0,
        }
    }

    /// Advances the plant over one control period with the voltage `v` (V)
    /// held; `on_substep` sees the payload rate (rad/s) at the start of each
    /// substep (the gyro's own dynamics follow it), once the substep is
    /// integrated. The same integrator as
    /// [`PlantConfig::step_lanes`], on one lane.
    pub fn step_period(
        &self,
        state: &mut PlantState,
        v: f64,
        inp: &PeriodInputs<'_>,
        mut on_substep: impl FnMut(f64),
    ) {
        let c = self.lane_constants(&[inp.scales]);
        let mut lanes = PlantLanes::<1>::splat(state);
        self.step_dispatch(&mut lanes, &c, &[v], inp, |s: &Substep<'_, 1>| {
            on_substep(s.w_payload[0])
        });
        *state = lanes.lane(0);
    }

    /// Advances `L` plants over one control period in lock-step, lane `l`
    /// with the voltage `v[l]` (V) held and the constants of lane `l` of `c`;
    /// `on_substep` sees the payload rates (rad/s) at the start of each
    /// substep. Each lane's arithmetic is that of a run on its own, so a lane
    /// gives bitwise the same result whatever the other lanes and `L` are.
    /// Allocates nothing.
    pub fn step_lanes<const L: usize>(
        &self,
        state: &mut PlantLanes<L>,
        c: &PlantLaneConstants<L>,
        v: &[f64; L],
        inp: &LaneInputs<'_, L>,
        mut on_substep: impl FnMut(&[f64; L]),
    ) {
        step_lanes_versioned(self, state, c, v, inp, |s: &Substep<'_, L>| {
            on_substep(s.w_payload)
        });
    }

    /// [`PlantConfig::step_lanes`], with `on_substep` given each substep's
    /// [`Substep`] (rates and angles) once it is integrated: for sensors
    /// that run inside the integration, such as a resolver's converter.
    pub fn step_lanes_sensed<const L: usize>(
        &self,
        state: &mut PlantLanes<L>,
        c: &PlantLaneConstants<L>,
        v: &[f64; L],
        inp: &LaneInputs<'_, L>,
        on_substep: impl FnMut(&Substep<'_, L>),
    ) {
        step_lanes_versioned(self, state, c, v, inp, on_substep);
    }

    #[inline(always)]
    fn step_dispatch<const L: usize>(
        &self,
        state: &mut PlantLanes<L>,
        c: &PlantLaneConstants<L>,
        v: &[f64; L],
        inp: &impl StageRates<L>,
        on: impl FnMut(&Substep<'_, L>),
    ) {
        let rigid = self.two_mass.is_none();
        let lugre = matches!(self.friction, Friction::LuGre(..));
        let select = !self.uniform_curve;
        // Terms beyond the gimbal, motor and friction: they need `sin`,
        // `powf`, or are exactly zero for most platforms.
        let extras = self.cable != 0.0
            || self.imbalance != 0.0
            || self.follow_up != 0.0
            || self.power_law
            || !inp.azimuth_only()
            || inp.elevation().1.to_bits() != 1.0f64.to_bits();
        macro_rules! go {
            ($($r:literal, $l:literal, $s:literal, $x:literal);*) => {
                match (rigid, lugre, select, extras) {
                    $(($r, $l, $s, $x) => self.step_impl::<L, $r, $l, $s, $x>(state, c, v, inp, on),)*
                }
            };
        }
        go!(
            true, false, false, false; true, false, false, true;
            true, false, true, false; true, false, true, true;
            true, true, false, false; true, true, false, true;
            true, true, true, false; true, true, true, true;
            false, false, false, false; false, false, false, true;
            false, false, true, false; false, false, true, true;
            false, true, false, false; false, true, false, true;
            false, true, true, false; false, true, true, true
        )
    }

    #[inline(always)]
    fn step_impl<
        const L: usize,
        const RIGID: bool,
        const LUGRE: bool,
        const SELECT: bool,
        const EXTRAS: bool,
    >(
        &self,
        state: &mut PlantLanes<L>,
        c: &PlantLaneConstants<L>,
        v: &[f64; L],
        inp: &impl StageRates<L>,
        mut on_substep: impl FnMut(&Substep<'_, L>),
    ) {
        let h = self.h;
        let mut v = *v;
        for x in &mut v {
            if !x.is_finite() {
                *x = 0.0;
            }
        }
        let (sin_elevation, cos_elevation) = inp.elevation();
        let mut s = StageCommon {
            sin_elevation,
            cos_elevation,
            azimuth_only: inp.azimuth_only(),
            drive: [0.0; L],
            drive_bias: [[0.0; L]; 2],
            bristle: state.bristle,
        };
        for ((d, k), v) in s.drive.iter_mut().zip(&c.drive_per_volt).zip(&v) {
            *d = k * v;
        }
        s.set_drive_bias(c);
        let mut m = Mech {
            theta: state.theta,
            wm: state.w_shaft,
            wl: if RIGID {
                state.w_shaft
            } else {
                state.w_payload
            },
            twist: state.twist,
            theta_oag: state.theta_oag,
        };
        let electrical = self.current_bw.is_some() || self.motor.is_some();
        let sixth = h / 6.0;
        let zero = Derivative::ZERO;
        let (mut k1, mut k2, mut k3, mut k4) = (zero, zero, zero, zero);
        for n in 0..self.substeps as usize {
            // The substep's start, for `on_substep` once it is integrated.
            let (wl0, theta0, theta_oag0) = (m.wl, m.theta, m.theta_oag);
            let j = 2 * n;
            if electrical {
                self.motor_drive(state, c, &v, &m.wm, &mut s.drive);
                s.set_drive_bias(c);
            }
            if LUGRE {
                self.bristle_step::<L, SELECT, EXTRAS>(state, c, &s, inp, j, &m);
                s.bristle = state.bristle;
            }
            let rates = |j: usize| {
                let z = inp.yaw(j);
                let (x, y) = if EXTRAS && !s.azimuth_only {
                    inp.roll_pitch(j)
                } else {
                    ([0.0; L], [0.0; L])
                };
                (z, x, y)
            };
            let (z1, x1, y1) = rates(j);
            let (z2, x2, y2) = rates(j + 1);
            let (z4, x4, y4) = rates(j + 2);
            macro_rules! stage {
                ($first:literal, $a:expr, $k:expr, $out:expr, $z:expr, $x:expr, $y:expr) => {
                    for l in 0..L {
                        self.stage_lane::<L, RIGID, LUGRE, SELECT, EXTRAS, $first>(
                            c,
                            &s,
                            ($z[l], $x[l], $y[l]),
                            &m,
                            $a,
                            $k,
                            l,
                            $out,
                        );
                    }
                };
            }
            stage!(true, 0.0, &zero, &mut k1, z1, x1, y1);
            stage!(false, 0.5 * h, &k1, &mut k2, z2, x2, y2);
            stage!(false, 0.5 * h, &k2, &mut k3, z2, x2, y2);
            stage!(false, h, &k3, &mut k4, z4, x4, y4);
            let comb = |a: f64, b: f64, c: f64, d: f64| sixth * (a + 2.0 * b + 2.0 * c + d);
            for l in 0..L {
                m.theta[l] += comb(k1.w2[l], k2.w2[l], k3.w2[l], k4.w2[l]);
                // wm + h/6 (k1 + 2 k2 + 2 k3 + p4 - q4 e4), with e4 last.
                let early = k1.shaft(l) + 2.0 * k2.shaft(l) + 2.0 * k3.shaft(l) + k4.p[l];
                m.wm[l] = (m.wm[l] + sixth * early) - (sixth * k4.q[l]) * k4.e[l];
            }
            if EXTRAS {
                for l in 0..L {
                    let d = [
                        k1.theta_oag[l],
                        k2.theta_oag[l],
                        k3.theta_oag[l],
                        k4.theta_oag[l],
                    ];
                    m.theta_oag[l] += comb(d[0], d[1], d[2], d[3]);
                }
            }
            if RIGID {
                m.wl = m.wm;
            } else {
                for l in 0..L {
                    m.wl[l] += comb(k1.payload[l], k2.payload[l], k3.payload[l], k4.payload[l]);
                    m.twist[l] += comb(k1.twist[l], k2.twist[l], k3.twist[l], k4.twist[l]);
                }
            }
            on_substep(&Substep {
                w_payload: &wl0,
                theta: [&theta0, &m.theta],
                theta_oag: [&theta_oag0, &m.theta_oag],
            });
        }
        state.theta = m.theta;
        state.w_shaft = m.wm;
        state.w_payload = m.wl;
        state.twist = m.twist;
        state.theta_oag = m.theta_oag;
        state.time += self.ts;
    }

    /// Motor torque / J over a substep: the current loop (exact for the held
    /// command; its average over the substep drives the mechanics) and the
    /// back-EMF limit.
    #[inline(always)]
    fn motor_drive<const L: usize>(
        &self,
        state: &mut PlantLanes<L>,
        c: &PlantLaneConstants<L>,
        v: &[f64; L],
        wm: &[f64; L],
        drive: &mut [f64; L],
    ) {
        let kt = self.motor.map_or(self.ke, |[kt, _, _]| kt);
        let [decay, average] = self.current_decay;
        for l in 0..L {
            let mut ic = c.ke[l] * v[l] / kt;
            if let Some([kt, r, vs]) = self.motor {
                let emf = kt * wm[l];
                ic = ic.max((-vs - emf) / r).min((vs - emf) / r);
            }
            let i_avg = if self.current_bw.is_some() {
                let i0 = state.current[l];
                state.current[l] = ic + (i0 - ic) * decay;
                ic + (i0 - ic) * average
            } else {
                state.current[l] = ic;
                ic
            };
            drive[l] = kt * i_avg * c.inv_shaft[l];
        }
    }

    /// LuGre bristle state over a substep: exact for the rate `w2` held at
    /// the substep start.
    #[inline(always)]
    fn bristle_step<const L: usize, const SELECT: bool, const EXTRAS: bool>(
        &self,
        state: &mut PlantLanes<L>,
        c: &PlantLaneConstants<L>,
        s: &StageCommon<L>,
        inp: &impl StageRates<L>,
        j: usize,
        m: &Mech<L>,
    ) {
        let Friction::LuGre(_, lugre) = &self.friction else {
            return;
        };
        let z = inp.yaw(j);
        let (x, y) = inp.roll_pitch(j);
        let geometry = (s.sin_elevation, s.cos_elevation, s.azimuth_only);
        for l in 0..L {
            let az = self.carrier_azimuth_lane::<EXTRAS>(
                geometry,
                z[l],
                (x[l], y[l]),
                m.theta[l],
                m.theta_oag[l],
            );
            let w2 = m.wm[l] - az;
            let (negative, right) = (w2 < 0.0, m.theta[l] > 0.0);
            let e = self.stribeck_exponential::<L, SELECT, EXTRAS>(c, l, w2, negative, right);
            let g = pick::<L, SELECT>(&c.coulomb, l, negative, right)
                + pick::<L, SELECT>(&c.drop, l, negative, right) * e;
            state.bristle[l] = lugre.z_step(g * c.inertia[l], state.bristle[l], w2, self.h);
        }
    }

    /// Relative rate `w2` of the shaft at the period start, rad/s, given the
    /// period's first carrier sample.
    pub fn relative_rate(&self, state: &PlantState, inp: &PeriodInputs<'_>) -> f64 {
        let [z] = inp.yaw(0);
        let ([x], [y]) = inp.roll_pitch(0);
        let g = (inp.sin_elevation, inp.cos_elevation, inp.azimuth_only);
        state.w_shaft
            - self.carrier_azimuth_lane::<true>(g, z, (x, y), state.theta, state.theta_oag)
    }

    /// Relative rates `w2` of every lane at the period start, rad/s.
    pub fn relative_rates<const L: usize>(
        &self,
        state: &PlantLanes<L>,
        inp: &LaneInputs<'_, L>,
    ) -> [f64; L] {
        let z = inp.yaw(0);
        let (x, y) = inp.roll_pitch(0);
        let g = (inp.sin_elevation, inp.cos_elevation, inp.azimuth_only);
        let mut w2 = [0.0; L];
        for l in 0..L {
            let az = self.carrier_azimuth_lane::<true>(
                g,
                z[l],
                (x[l], y[l]),
                state.theta[l],
                state.theta_oag[l],
            );
            w2[l] = state.w_shaft[l] - az;
        }
        w2
    }

    /// OAG rate relative to the carrier `dthA/dt`, rad/s.
    pub fn oag_rate(&self, state: &PlantState) -> f64 {
        self.oag_rate_of(state.theta)
    }

    /// OAG rate relative to the carrier `dthA/dt`, rad/s, at IAG angle `theta` (rad).
    #[inline]
    pub fn oag_rate_of(&self, theta: f64) -> f64 {
        self.follow_up * theta
    }
}
