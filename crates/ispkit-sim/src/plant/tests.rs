//! Tests of the plant: closed forms, convergence orders and invariants.

use super::*;
use ispkit_core::friction::LuGreParams;

const TS: f64 = 1e-3;

fn zero_friction() -> FrictionTruthParams {
    FrictionTruthParams::Static {
        curve: ImprovedStribeckParams::uniform(StribeckParams {
            coulomb: 0.0,
            static_friction: 0.0,
            stribeck_velocity: 0.01,
            exponent: 2.0,
            viscous: 0.0,
        }),
    }
}

/// Viscous friction alone, N m s/rad (no Coulomb or static part).
fn viscous_friction(viscous: f64) -> FrictionTruthParams {
    FrictionTruthParams::Static {
        curve: ImprovedStribeckParams::uniform(StribeckParams {
            coulomb: 0.0,
            static_friction: 0.0,
            viscous,
            ..StribeckParams::default()
        }),
    }
}

fn still(stages: usize) -> Vec<[f64; 3]> {
    vec![[0.0; 3]; stages]
}

fn inputs(carrier: &[[f64; 3]]) -> PeriodInputs<'_> {
    PeriodInputs {
        carrier,
        azimuth_only: true,
        sin_elevation: 0.0,
        cos_elevation: 1.0,
        scales: PlantScales::NOMINAL,
    }
}

fn run(p: &PlantParams, v: f64, periods: usize) -> PlantState {
    let c = p.try_build("plant", TS, 10).unwrap();
    let car = still(c.stage_count());
    let mut s = c.initial_state();
    for _ in 0..periods {
        c.step_period(&mut s, v, &inputs(&car), |_| {});
    }
    s
}

#[test]
fn rigid_body_without_friction_is_a_double_integrator() {
    // J dw/dt = Ke v: w = Ke v t / J, theta = Ke v t^2 / (2 J).
    let p = PlantParams {
        friction: zero_friction(),
        ..PlantParams::default()
    };
    let s = run(&p, 1.0, 1000);
    let t = 1.0;
    assert!((s.w_shaft - 0.6 * t / 0.05).abs() < 1e-10);
    assert!((s.theta - 0.6 * t * t / 0.1).abs() < 1e-9);
    assert!((s.time - 1.0).abs() < 1e-12);
}

#[test]
fn viscous_friction_gives_the_exponential_approach() {
    // J dw/dt = Ke v - B w: w = (Ke v / B)(1 - exp(-B t / J)); RK4 error O(h^4).
    let p = PlantParams {
        friction: viscous_friction(0.5),
        ..PlantParams::default()
    };
    let s = run(&p, 1.0, 100);
    let exact = 0.6 / 0.5 * (1.0 - (-0.5 * 0.1 / 0.05f64).exp());
    assert!(
        (s.w_shaft - exact).abs() < 1e-12,
        "{} vs {exact}",
        s.w_shaft
    );
}

#[test]
fn rk4_error_falls_with_the_fourth_power_of_the_step() {
    // Cable spring + viscous: a damped oscillator with a closed form.
    let base = PlantParams {
        friction: viscous_friction(0.1),
        cable_stiffness: 50.0,
        initial_angle_deg: 10.0,
        ..PlantParams::default()
    };
    let (j, b, k) = (0.05f64, 0.1f64, 50.0f64);
    let wd = (k / j - (b / (2.0 * j)).powi(2)).sqrt();
    let sigma = b / (2.0 * j);
    let th0 = 10f64.to_radians();
    let t = 0.5;
    let exact = th0 * (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin());
    let err = |n: u32| {
        let c = base.try_build("plant", TS, n).unwrap();
        let car = still(c.stage_count());
        let mut s = c.initial_state();
        for _ in 0..500 {
            c.step_period(&mut s, 0.0, &inputs(&car), |_| {});
        }
        (s.theta - exact).abs()
    };
    let (e1, e2) = (err(1), err(2));
    let order = (e1 / e2).log2();
    assert!((3.6..4.4).contains(&order), "order {order}: {e1} {e2}");
}

#[test]
fn two_mass_mode_rings_at_its_frequency() {
    // Free-free: an initial twist oscillates at f with damping 0.
    let p = PlantParams {
        friction: zero_friction(),
        structural_mode: Some(StructuralModeParams {
            frequency_hz: 100.0,
            damping: 0.0,
            payload_fraction: 0.4,
        }),
        ..PlantParams::default()
    };
    let c = p.try_build("plant", TS, 20).unwrap();
    let car = still(c.stage_count());
    let mut s = c.initial_state();
    s.twist = 1e-4;
    let mut crossings = Vec::new();
    let mut prev = s.twist;
    let mut k = 0;
    while k < 100 {
        c.step_period(&mut s, 0.0, &inputs(&car), |_| {});
        k += 1;
        if prev > 0.0 && s.twist <= 0.0 {
            crossings.push(k);
        }
        prev = s.twist;
    }
    // 100 ms at 100 Hz: 10 periods, one downward crossing each.
    assert_eq!(crossings.len(), 10, "{crossings:?}");
    // Momentum is conserved: Jm wm + Jl wl = 0.
    let (jm, jl) = (0.05 * 0.6, 0.05 * 0.4);
    assert!((jm * s.w_shaft + jl * s.w_payload).abs() < 1e-12);
}

#[test]
fn current_loop_is_a_first_order_lag_and_back_emf_limits_the_speed() {
    // Current loop: torque after one period = Ke v (1 - e^{-wc t}) on average.
    let p = PlantParams {
        friction: zero_friction(),
        current_loop: Some(CurrentLoopParams {
            bandwidth_hz: 100.0,
        }),
        ..PlantParams::default()
    };
    let s = run(&p, 1.0, 1);
    // w = (Ke v / J) [t - (1 - e^{-wc t}) / wc] exactly (torque integrated).
    let wc = 2.0 * std::f64::consts::PI * 100.0;
    let exact = 0.6 / 0.05 * (TS - (1.0 - (-wc * TS).exp()) / wc);
    assert!(
        (s.w_shaft - exact).abs() < 1e-9 * exact.abs().max(1.0),
        "{} {exact}",
        s.w_shaft
    );
    // Back-EMF: the speed settles where R i + Kt w = Vs with i -> 0: w = Vs / Kt.
    let p = PlantParams {
        friction: zero_friction(),
        motor: Some(MotorParams {
            torque_constant: 0.3,
            resistance: 2.0,
            supply_voltage: 3.0,
        }),
        ..PlantParams::default()
    };
    // The amplifier saturates (i_c = 20 A): R i = Vs - Kt w, so
    // J dw/dt = Kt (Vs - Kt w) / R: w = (Vs / Kt)(1 - exp(-t / tau)), tau = J R / Kt^2.
    let s = run(&p, 10.0, 3000);
    let tau = 0.05 * 2.0 / (0.3f64 * 0.3);
    let exact = 10.0 * (1.0 - (-3.0 / tau).exp());
    assert!(
        (s.w_shaft - exact).abs() < 1e-3 * exact,
        "{} vs {exact}",
        s.w_shaft
    );
}

#[test]
fn lugre_truth_slides_on_its_stribeck_curve() {
    // Constant voltage against LuGre friction: terminal speed where
    // Ke v = Tf(w) on the Stribeck curve (g(w) + B w).
    let curve = StribeckParams {
        viscous: 0.2,
        ..StribeckParams::default()
    };
    let p = PlantParams {
        friction: FrictionTruthParams::LuGre {
            curve: ImprovedStribeckParams::uniform(curve),
            bristles: LuGreParams {
                stiffness: 4000.0,
                damping: 0.0,
            },
        },
        ..PlantParams::default()
    };
    let v = 0.2; // 0.12 N m: w = (0.12 - 0.04) / 0.2 = 0.4 rad/s (g = Tc there).
    let s = run(&p, v, 3000);
    // What is left is the transient 0.4 exp(-t B / J) = 2.5e-6 at t = 3 s.
    assert!((s.w_shaft - 0.4).abs() < 5e-6, "{}", s.w_shaft);
    // Below the breakaway torque it sticks: presliding only.
    // With critically damped bristles (sigma1 = 2 sqrt(sigma0 J)) it settles
    // at the presliding deflection F / sigma0. (Undamped bristles ring and
    // LuGre then creeps: its known drift under oscillating sub-breakaway
    // forces, Dupont et al. 2002.)
    let p = PlantParams {
        friction: FrictionTruthParams::LuGre {
            curve: ImprovedStribeckParams::uniform(curve),
            bristles: LuGreParams {
                stiffness: 4000.0,
                damping: 2.0 * (4000.0f64 * 0.05).sqrt(),
            },
        },
        ..PlantParams::default()
    };
    let s = run(&p, 0.05, 2000); // 0.03 N m < Ts = 0.06
    let presliding = 0.03 / 4000.0;
    assert!(s.w_shaft.abs() < 1e-9, "{s:?}");
    assert!((s.bristle - presliding).abs() < 1e-3 * presliding, "{s:?}");
    assert!(s.theta > 0.0 && s.theta < 2.0 * presliding, "{s:?}");
}

#[test]
fn follow_up_loop_recentres_the_inner_gimbal() {
    // With the shaft held still in inertial space the carrier yaws at a
    // constant rate; the OAG follows, so th2 tends to a constant offset
    // w / (2 pi f) and the OAG takes up the motion.
    let p = PlantParams {
        friction: zero_friction(),
        inertia: 1e6, // effectively held in inertial space
        follow_up_hz: 1.0,
        ..PlantParams::default()
    };
    let c = p.try_build("plant", TS, 10).unwrap();
    let car = vec![[0.0, 0.0, 0.01]; c.stage_count()];
    let mut s = c.initial_state();
    for _ in 0..5000 {
        c.step_period(&mut s, 0.0, &inputs(&car), |_| {});
    }
    // d th2/dt = -(w + kf th2) -> th2 = -w / kf.
    let kf = 2.0 * std::f64::consts::PI;
    assert!((s.theta + 0.01 / kf).abs() < 1e-6, "{}", s.theta);
}

/// Lane `l` of `L` plants stepped together against the same plant,
/// inputs and voltages stepped alone: bitwise equal.
fn lanes_match_single_runs<const L: usize>(p: &PlantParams, tilt: bool, cos_el: f64) {
    let c = p.try_build("plant", TS, 8).unwrap();
    let scales: [PlantScales; L] = core::array::from_fn(|l| PlantScales {
        friction: 1.0 + 0.1 * l as f64,
        viscous: 1.0 - 0.05 * l as f64,
        ke: 1.0 + 0.02 * l as f64,
        inertia: 1.0 + 0.03 * l as f64,
    });
    let constants = c.lane_constants(&scales);
    let stages = c.stage_count();
    let mut lanes = PlantLanes::<L>::splat(&c.initial_state());
    let mut single: [PlantState; L] = core::array::from_fn(|l| {
        let mut s = c.initial_state();
        s.theta = 0.01 * l as f64 - 0.005;
        lanes.set_lane(l, &s);
        s
    });
    let (sin_el, cos_el) = ((1.0 - cos_el * cos_el).sqrt(), cos_el);
    for k in 0..300 {
        let t = k as f64 * TS;
        let rate = |l: usize, j: usize, axis: usize| {
            let tj = t + j as f64 * 0.5 * TS / 8.0;
            let on = if axis == 2 || tilt { 1.0 } else { 0.0 };
            on * (0.05 + 0.01 * l as f64)
                * (std::f64::consts::TAU * (0.7 + axis as f64) * tj + l as f64).sin()
        };
        let axis = |a: usize| -> Vec<[f64; L]> {
            (0..stages)
                .map(|j| core::array::from_fn(|l| rate(l, j, a)))
                .collect()
        };
        let (roll, pitch, yaw) = (axis(0), axis(1), axis(2));
        let v: [f64; L] = core::array::from_fn(|l| {
            let w = lanes.w_payload[l];
            -40.0 * w + 0.3 * (7.0 * t + l as f64).sin()
        });
        let inp = LaneInputs {
            yaw: &yaw,
            roll: &roll,
            pitch: &pitch,
            azimuth_only: !tilt,
            sin_elevation: sin_el,
            cos_elevation: cos_el,
        };
        let mut seen = [[0.0; L]; 8];
        let mut n = 0;
        c.step_lanes(&mut lanes, &constants, &v, &inp, |wl: &[f64; L]| {
            seen[n] = *wl;
            n += 1;
        });
        for (l, s) in single.iter_mut().enumerate() {
            let carrier: Vec<[f64; 3]> = (0..stages)
                .map(|j| [roll[j][l], pitch[j][l], yaw[j][l]])
                .collect();
            let inp = PeriodInputs {
                carrier: &carrier,
                azimuth_only: !tilt,
                sin_elevation: sin_el,
                cos_elevation: cos_el,
                scales: scales[l],
            };
            let mut n = 0;
            c.step_period(s, v[l], &inp, |wl| {
                assert_eq!(wl.to_bits(), seen[n][l].to_bits());
                n += 1;
            });
            let lane = lanes.lane(l);
            for (a, b) in [
                (lane.theta, s.theta),
                (lane.w_shaft, s.w_shaft),
                (lane.w_payload, s.w_payload),
                (lane.twist, s.twist),
                (lane.current, s.current),
                (lane.bristle, s.bristle),
                (lane.theta_oag, s.theta_oag),
            ] {
                assert_eq!(a.to_bits(), b.to_bits(), "lane {l} at period {k}");
            }
        }
    }
    assert!(lanes.w_shaft.iter().all(|w| w.is_finite() && *w != 0.0));
}

#[test]
fn each_lane_of_a_batch_is_the_plant_stepped_alone() {
    // CB-1's plant: rigid, static, one curve.
    lanes_match_single_runs::<3>(&PlantParams::default(), false, 1.0);
    lanes_match_single_runs::<8>(&PlantParams::default(), false, 1.0);
    // Everything: four sub-movements with biases and a non-square
    // exponent, LuGre, a structural mode, the current loop and back-EMF,
    // cable, imbalance, follow-up, a tilted azimuth axis on a rolling and
    // pitching carrier.
    let mut curve = ImprovedStribeckParams::uniform(StribeckParams::default());
    curve.pos_right.coulomb = 0.05;
    curve.neg_left.stribeck_velocity = 0.02;
    curve.neg_right.exponent = 1.5;
    curve.bias_left = -0.003;
    curve.bias_right = 0.002;
    let full = |friction| PlantParams {
        friction,
        current_loop: Some(CurrentLoopParams {
            bandwidth_hz: 1500.0,
        }),
        motor: Some(MotorParams {
            torque_constant: 0.3,
            resistance: 4.0,
            supply_voltage: 28.0,
        }),
        cable_stiffness: 0.2,
        imbalance_torque: 0.004,
        imbalance_phase_deg: 30.0,
        structural_mode: Some(StructuralModeParams {
            frequency_hz: 150.0,
            damping: 0.02,
            payload_fraction: 0.6,
        }),
        follow_up_hz: 0.5,
        ..PlantParams::default()
    };
    let lugre = FrictionTruthParams::LuGre {
        curve,
        bristles: LuGreParams {
            stiffness: 3000.0,
            damping: 0.02,
        },
    };
    lanes_match_single_runs::<3>(&full(lugre), true, 0.9);
    lanes_match_single_runs::<4>(&full(FrictionTruthParams::Static { curve }), false, 1.0);
    // Four sub-movements on an otherwise plain plant (selects, no extras).
    let plain = PlantParams {
        friction: FrictionTruthParams::Static {
            curve: ImprovedStribeckParams {
                neg_right: StribeckParams::default(),
                ..curve
            },
        },
        ..PlantParams::default()
    };
    lanes_match_single_runs::<2>(&plain, false, 1.0);
}

#[test]
fn settings_errors_name_the_key() {
    let p = PlantParams {
        inertia: -1.0,
        ..PlantParams::default()
    };
    let e = p.try_build("plant", TS, 10).unwrap_err().to_string();
    assert!(e.starts_with("`plant.inertia`"), "{e}");
    let p = PlantParams {
        structural_mode: Some(StructuralModeParams {
            frequency_hz: 5000.0,
            damping: 0.02,
            payload_fraction: 0.5,
        }),
        ..PlantParams::default()
    };
    let e = p.try_build("plant", TS, 10).unwrap_err().to_string();
    assert!(e.contains("plant.structural_mode.frequency_hz"), "{e}");
    assert!(PlantParams::default().try_build("plant", TS, 0).is_err());
}
