//! The 21 search coordinates of the velocity-loop model and their map to
//! the 24 parameters (see the module docs of [`super`]), and the reduced
//! coordinates of a search with some of them fixed.

use super::*;

/// Number of search coordinates.
pub(super) const DIM: usize = 21;

/// The 24 parameters from the 21 search coordinates (module docs).
pub(super) fn to_parameters(x: &[f64]) -> [f64; 24] {
    let g = |i: usize| x.get(i).copied().unwrap_or(f64::NAN);
    let mut p = [0.0; 24];
    p[0] = 1.0;
    p[1] = 10f64.powf(g(0));
    for (i, sub) in SUBS.iter().enumerate() {
        let h = usize::from(sub.half_plane() == HalfPlane::Right);
        let base = 2 + 5 * i;
        p[base] = g(1 + h);
        p[base + 1] = g(1 + h) + g(3 + i);
        p[base + 2] = g(7 + i);
        p[base + 3] = g(11 + i);
        p[base + 4] = g(15 + i);
    }
    p[22] = g(19);
    p[23] = g(20);
    p
}

/// `∂p_j / ∂x_i` of [`to_parameters`], row `j`.
pub(super) fn map_jacobian(x: &[f64]) -> Vec<[f64; DIM]> {
    let mut jm = vec![[0.0; DIM]; 24];
    jm[1][0] = 10f64.powf(x[0]) * core::f64::consts::LN_10;
    for (i, sub) in SUBS.iter().enumerate() {
        let h = usize::from(sub.half_plane() == HalfPlane::Right);
        let base = 2 + 5 * i;
        jm[base][1 + h] = 1.0;
        jm[base + 1][1 + h] = 1.0;
        jm[base + 1][3 + i] = 1.0;
        jm[base + 2][7 + i] = 1.0;
        jm[base + 3][11 + i] = 1.0;
        jm[base + 4][15 + i] = 1.0;
    }
    jm[22][19] = 1.0;
    jm[23][20] = 1.0;
    jm
}

/// The 21 search coordinates of a 24-parameter vector (the inverse of
/// [`to_parameters`] where the record identifies it: a half-plane's Coulomb
/// level is the mean of its two directions').
pub(super) fn to_coordinates(p: &[f64; 24]) -> [f64; DIM] {
    let mut x = [0.0; DIM];
    x[0] = p[1].max(1e-300).log10();
    let mut tc = [0.0; 2];
    for (i, sub) in SUBS.iter().enumerate() {
        let h = usize::from(sub.half_plane() == HalfPlane::Right);
        tc[h] += 0.5 * p[2 + 5 * i];
    }
    x[1] = tc[0];
    x[2] = tc[1];
    for (i, sub) in SUBS.iter().enumerate() {
        let h = usize::from(sub.half_plane() == HalfPlane::Right);
        let base = 2 + 5 * i;
        x[3 + i] = (p[base + 1] - tc[h]).max(0.0);
        x[7 + i] = p[base + 2];
        x[11 + i] = p[base + 3];
        x[15 + i] = p[base + 4];
    }
    x[19] = p[22];
    x[20] = p[23];
    x
}

/// The searched coordinates among the [`DIM`]: the free ones, the others
/// held at their fixed values.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Reduced {
    /// Index (among the `DIM`) of each searched coordinate.
    pub(super) free: Vec<usize>,
    /// The full coordinate vector with the fixed values in place (free
    /// entries are overwritten by [`Reduced::expand`]).
    pub(super) template: [f64; DIM],
}

impl Reduced {
    pub(super) fn new(fixed: &[Option<f64>; DIM]) -> Self {
        let mut template = [0.0; DIM];
        let mut free = Vec::with_capacity(DIM);
        for (i, f) in fixed.iter().enumerate() {
            match f {
                Some(v) => template[i] = *v,
                None => free.push(i),
            }
        }
        Reduced { free, template }
    }

    /// The full coordinates of the searched ones `y`.
    pub(super) fn expand(&self, y: &[f64]) -> [f64; DIM] {
        let mut x = self.template;
        for (&i, v) in self.free.iter().zip(y) {
            x[i] = *v;
        }
        x
    }

    /// The searched coordinates of the full ones `x`.
    pub(super) fn reduce(&self, x: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .map(|&i| x.get(i).copied().unwrap_or(f64::NAN))
            .collect()
    }

    /// `∂p_j / ∂y_a` of the 24 parameters in the searched coordinates `y`,
    /// row `j` (the columns of [`map_jacobian`] at the free coordinates).
    pub(super) fn map_jacobian(&self, y: &[f64]) -> Vec<Vec<f64>> {
        let full = map_jacobian(&self.expand(y));
        full.iter()
            .map(|row| self.free.iter().map(|&i| row[i]).collect())
            .collect()
    }
}

/// The name of each of the [`DIM`] search coordinates.
pub(super) fn coordinate_names() -> Vec<String> {
    let mut names = vec![
        "log10_b".to_owned(),
        "left.coulomb".to_owned(),
        "right.coulomb".to_owned(),
    ];
    for family in ["static_excess", "stribeck_velocity", "exponent", "viscous"] {
        for sub in SUBS {
            names.push(format!("{}.{family}", sub.name()));
        }
    }
    names.push("bias_left".to_owned());
    names.push("bias_right".to_owned());
    names
}
