use super::coordinates::map_jacobian;
use super::*;

/// A record of two periods whose first rate is `w0` deg/s (then -1).
fn two_periods(w0: f64) -> VelocityLoopData {
    VelocityLoopData {
        v: vec![1.0, -1.0],
        w: vec![w0, -1.0],
        theta: vec![1.0, -1.0],
        ke: 0.5,
        ts: 1e-3,
    }
}

#[test]
fn input_delay_returns_the_voltage_d_periods_old() {
    let mut d = InputDelay::new(2);
    let out: Vec<f64> = [1.0, 2.0, 3.0, 4.0, 5.0].map(|v| d.push(v)).to_vec();
    assert_eq!(out, [0.0, 0.0, 1.0, 2.0, 3.0]);
    let mut d = InputDelay::new(0);
    assert_eq!(d.push(7.0), 7.0);
    let mut d = InputDelay::new(100);
    for _ in 0..InputDelay::MAX {
        assert_eq!(d.push(1.0), 0.0);
    }
    assert_eq!(d.push(2.0), 1.0, "clamped to MAX = 7 periods");
}

#[test]
fn the_search_coordinates_map_to_the_24_parameters_and_back() {
    let x: Vec<f64> = (0..DIM).map(|i| 0.01 * (i as f64 + 1.0)).collect();
    let p = to_parameters(&x);
    assert_eq!(p[0], 1.0);
    assert!((p[1] - 10f64.powf(0.01)).abs() < 1e-15);
    // pos_left (left half-plane): Coulomb x1, static x1 + x3.
    assert_eq!(p[2], x[1]);
    assert!((p[3] - (x[1] + x[3])).abs() < 1e-15);
    // neg_right (right half-plane): Coulomb x2, static x2 + x6.
    assert_eq!(p[17], x[2]);
    assert!((p[18] - (x[2] + x[6])).abs() < 1e-15);
    let back = to_coordinates(&p);
    for (a, b) in back.iter().zip(&x) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // The map's Jacobian against central differences.
    let jm = map_jacobian(&x);
    for i in 0..DIM {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[i] += 1e-6;
        xm[i] -= 1e-6;
        let (pp, pm) = (to_parameters(&xp), to_parameters(&xm));
        for j in 0..24 {
            let fd = (pp[j] - pm[j]) / 2e-6;
            assert!(
                (fd - jm[j][i]).abs() < 1e-6,
                "d p{j} / d x{i}: {fd} vs {}",
                jm[j][i]
            );
        }
    }
}

#[test]
fn fixed_coordinates_hold_their_values_and_the_reduced_map_is_its_derivative() {
    let fixed = FixedCoordinates {
        stribeck_velocity: None,
        exponent: Some(2.0),
        viscous: Some(0.0),
    }
    .values()
    .unwrap();
    let reduced = Reduced::new(&fixed);
    assert_eq!(reduced.free.len(), DIM - 8);
    // Exponents (coordinates 11..15) and viscous (15..19) are fixed.
    assert!(reduced.free.iter().all(|i| !(11..19).contains(i)));
    let y: Vec<f64> = (0..reduced.free.len())
        .map(|i| 0.013 * (i as f64 + 1.0))
        .collect();
    let p = to_parameters(&reduced.expand(&y));
    for (j, name) in VelocityLoopModel::PARAMETER_NAMES.iter().enumerate() {
        if name.ends_with(".exponent") {
            assert_eq!(p[j], 2.0, "{name}");
        }
        if name.ends_with(".viscous") {
            assert_eq!(p[j], 0.0, "{name}");
        }
    }
    // Round trip through the full coordinates.
    let back = reduced.reduce(&reduced.expand(&y));
    assert_eq!(back, y);
    // The delta-method map in the searched coordinates against central
    // differences of the 24 parameters; the fixed parameters' rows are
    // zero (their value is their interval).
    let jm = reduced.map_jacobian(&y);
    for a in 0..y.len() {
        let (mut yp, mut ym) = (y.clone(), y.clone());
        yp[a] += 1e-6;
        ym[a] -= 1e-6;
        let (pp, pm) = (
            to_parameters(&reduced.expand(&yp)),
            to_parameters(&reduced.expand(&ym)),
        );
        for j in 0..24 {
            let fd = (pp[j] - pm[j]) / 2e-6;
            let tol = 1e-6 * (1.0 + jm[j][a].abs());
            assert!(
                (fd - jm[j][a]).abs() < tol,
                "d p{j} / d y{a}: {fd} vs {}",
                jm[j][a]
            );
        }
    }
    for (j, name) in VelocityLoopModel::PARAMETER_NAMES.iter().enumerate() {
        if name.ends_with(".exponent") || name.ends_with(".viscous") {
            assert!(jm[j].iter().all(|g| *g == 0.0), "{name}");
        }
    }
    // The names of the 21 coordinates match the search box's.
    let data = two_periods(1.0);
    let all = Reduced::new(&[None; DIM]);
    let b = search_bounds(&data, &SimulationSettings::default(), &all).unwrap();
    assert_eq!(b.names(), coordinate_names().as_slice());
    let r = search_bounds(&data, &SimulationSettings::default(), &reduced).unwrap();
    assert_eq!(r.dimension(), DIM - 8);
}

#[test]
fn the_stribeck_bound_is_the_reach_times_the_largest_rate() {
    // Largest rate 2 deg/s = 0.0349 rad/s.
    let data = two_periods(2.0);
    let all = Reduced::new(&[None; DIM]);
    let wmax = 2.0 * RAD_PER_DEG;
    let at = |reach: f64| {
        let s = SimulationSettings {
            stribeck_reach: reach,
            ..SimulationSettings::default()
        };
        search_bounds(&data, &s, &all).unwrap().upper()[7]
    };
    assert!((at(0.5) - 0.5 * wmax).abs() < 1e-15);
    assert!((at(3.0) - 3.0 * wmax).abs() < 1e-15);
    // Capped by the settings' own upper bound (0.2 rad/s).
    assert_eq!(at(100.0), 0.2);
}
