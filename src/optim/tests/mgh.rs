//! The Moré–Garbow–Hillstrom test set (J. J. Moré, B. S. Garbow,
//! K. E. Hillstrom, "Testing unconstrained optimization software", ACM TOMS
//! 7(1), 17–41, 1981): all 35 sum-of-squares functions, standard starting
//! points, with the minimum values `f* = Σ f_i²` listed in the paper.
//!
//! Dimensions for the variable-size functions: Gulf m = 99, Box 3-D m = 10,
//! Watson n = 6, extended Rosenbrock n = 10, extended Powell n = 12,
//! penalty I and II n = 10, variably dimensioned, trigonometric, Brown
//! almost-linear, discrete BVP, discrete integral, Broyden tridiagonal and
//! banded n = 10, the three linear functions n = 5, m = 10, Chebyquad
//! n = m = 8.
//!
//! "Solved": for a nonzero `f*`, `f` agrees with the six digits the paper
//! quotes (they are truncated, "8.21487...", so `f* ≤ f ≤ f* + 1e-5·f*`
//! roughly); for minima known exactly (the linear functions, Brown
//! almost-linear's f = 1) `|f − f*| ≤ 1e-6·f*`; `f ≤ 1e-10` when `f* = 0`.
//! Where the paper lists a second, finite local minimum (Freudenstein–Roth
//! 48.9842..., Biggs EXP6 5.65565...·10⁻³, Brown almost-linear 1) reaching it
//! counts and is marked "local" in the table. Minima at infinity do not
//! count, nor does the trigonometric function's local minimum
//! 2.79506...·10⁻⁵ (n = 10), which is documented elsewhere (e.g. gonum's
//! `optimize/functions`) but not in the paper; the table flags it.

use super::support::{deck_tight, median};
use crate::optim::{minimize, Bounds, EvalFailure, JacobianMethod, Residuals, Settings};

type Fun = fn(&[f64], &mut [f64]);

pub struct Mgh {
    pub id: usize,
    pub name: &'static str,
    pub n: usize,
    pub m: usize,
    pub x0: Vec<f64>,
    /// Known minima `f* = Σ f_i²` with the number of significant digits
    /// quoted (0 = exact); the first is the global one.
    pub fstar: Vec<(f64, u32)>,
    f: Fun,
}

impl Residuals for Mgh {
    fn n_params(&self) -> usize {
        self.n
    }
    fn n_residuals(&self) -> usize {
        self.m
    }
    fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
        (self.f)(x, out);
        Ok(())
    }
}

impl Mgh {
    /// Which listed minimum `f` reaches, if any. The paper quotes nonzero
    /// minima *truncated* to six digits ("8.21487...·10⁻³"), so `f` must lie
    /// in `[f*, f* + one unit of the last quoted digit]`; a relative slack of
    /// 1e-13 below `f*` allows for rounding in evaluating `f` itself.
    pub fn solved(&self, f: f64) -> Option<usize> {
        self.fstar.iter().position(|&(fs, digits)| {
            if fs == 0.0 {
                f <= 1e-10
            } else if digits == 0 {
                ((f - fs) / fs).abs() <= 1e-6
            } else {
                let e = fs.abs().log10().floor() as i32;
                let unit = 10f64.powi(e - digits as i32 + 1);
                f >= fs * (1.0 - 1e-13) && f <= fs + unit
            }
        })
    }
}

const BARD_Y: [f64; 15] = [
    0.14, 0.18, 0.22, 0.25, 0.29, 0.32, 0.35, 0.39, 0.37, 0.58, 0.73, 0.96, 1.34, 2.10, 4.39,
];
const GAUSS_Y: [f64; 15] = [
    0.0009, 0.0044, 0.0175, 0.0540, 0.1295, 0.2420, 0.3521, 0.3989, 0.3521, 0.2420, 0.1295, 0.0540,
    0.0175, 0.0044, 0.0009,
];
const MEYER_Y: [f64; 16] = [
    34780.0, 28610.0, 23650.0, 19630.0, 16370.0, 13720.0, 11540.0, 9744.0, 8261.0, 7030.0, 6005.0,
    5147.0, 4427.0, 3820.0, 3307.0, 2872.0,
];
const KOWALIK_Y: [f64; 11] = [
    0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246,
];
const KOWALIK_U: [f64; 11] = [
    4.0, 2.0, 1.0, 0.5, 0.25, 0.167, 0.125, 0.1, 0.0833, 0.0714, 0.0625,
];
const OSBORNE1_Y: [f64; 33] = [
    0.844, 0.908, 0.932, 0.936, 0.925, 0.908, 0.881, 0.850, 0.818, 0.784, 0.751, 0.718, 0.685,
    0.658, 0.628, 0.603, 0.580, 0.558, 0.538, 0.522, 0.506, 0.490, 0.478, 0.467, 0.457, 0.448,
    0.438, 0.431, 0.424, 0.420, 0.414, 0.411, 0.406,
];
const OSBORNE2_Y: [f64; 65] = [
    1.366, 1.191, 1.112, 1.013, 0.991, 0.885, 0.831, 0.847, 0.786, 0.725, 0.746, 0.679, 0.608,
    0.655, 0.616, 0.606, 0.602, 0.626, 0.651, 0.724, 0.649, 0.649, 0.694, 0.644, 0.624, 0.661,
    0.612, 0.558, 0.533, 0.495, 0.500, 0.423, 0.395, 0.375, 0.372, 0.391, 0.396, 0.405, 0.428,
    0.429, 0.523, 0.562, 0.607, 0.653, 0.672, 0.708, 0.633, 0.668, 0.645, 0.632, 0.591, 0.559,
    0.597, 0.625, 0.739, 0.710, 0.729, 0.720, 0.636, 0.581, 0.428, 0.292, 0.162, 0.098, 0.054,
];

fn rosenbrock(x: &[f64], f: &mut [f64]) {
    f[0] = 10.0 * (x[1] - x[0] * x[0]);
    f[1] = 1.0 - x[0];
}
fn freudenstein_roth(x: &[f64], f: &mut [f64]) {
    f[0] = -13.0 + x[0] + ((5.0 - x[1]) * x[1] - 2.0) * x[1];
    f[1] = -29.0 + x[0] + ((x[1] + 1.0) * x[1] - 14.0) * x[1];
}
fn powell_badly_scaled(x: &[f64], f: &mut [f64]) {
    f[0] = 1e4 * x[0] * x[1] - 1.0;
    f[1] = (-x[0]).exp() + (-x[1]).exp() - 1.0001;
}
fn brown_badly_scaled(x: &[f64], f: &mut [f64]) {
    f[0] = x[0] - 1e6;
    f[1] = x[1] - 2e-6;
    f[2] = x[0] * x[1] - 2.0;
}
fn beale(x: &[f64], f: &mut [f64]) {
    for (i, (fi, y)) in f.iter_mut().zip([1.5, 2.25, 2.625]).enumerate() {
        *fi = y - x[0] * (1.0 - x[1].powi(i as i32 + 1));
    }
}
fn jennrich_sampson(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let k = (i + 1) as f64;
        *fi = 2.0 + 2.0 * k - ((k * x[0]).exp() + (k * x[1]).exp());
    }
}
fn helical_valley(x: &[f64], f: &mut [f64]) {
    let tpi = 2.0 * std::f64::consts::PI;
    let theta = if x[0] > 0.0 {
        (x[1] / x[0]).atan() / tpi
    } else if x[0] < 0.0 {
        (x[1] / x[0]).atan() / tpi + 0.5
    } else {
        0.25_f64.copysign(x[1])
    };
    f[0] = 10.0 * (x[2] - 10.0 * theta);
    f[1] = 10.0 * ((x[0] * x[0] + x[1] * x[1]).sqrt() - 1.0);
    f[2] = x[2];
}
fn bard(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let u = (i + 1) as f64;
        let v = (15 - i) as f64;
        let w = u.min(v);
        *fi = BARD_Y[i] - (x[0] + u / (v * x[1] + w * x[2]));
    }
}
fn gaussian(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let t = (7.0 - i as f64) / 2.0;
        *fi = x[0] * (-x[1] * (t - x[2]).powi(2) / 2.0).exp() - GAUSS_Y[i];
    }
}
fn meyer(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let t = 45.0 + 5.0 * (i + 1) as f64;
        *fi = x[0] * (x[1] / (t + x[2])).exp() - MEYER_Y[i];
    }
}
fn gulf(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let t = (i + 1) as f64 / 100.0;
        let y = 25.0 + (-50.0 * t.ln()).powf(2.0 / 3.0);
        *fi = (-(y - x[1]).abs().powf(x[2]) / x[0]).exp() - t;
    }
}
fn box3d(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let t = 0.1 * (i + 1) as f64;
        *fi = (-t * x[0]).exp() - (-t * x[1]).exp() - x[2] * ((-t).exp() - (-10.0 * t).exp());
    }
}
fn powell_singular(x: &[f64], f: &mut [f64]) {
    f[0] = x[0] + 10.0 * x[1];
    f[1] = 5f64.sqrt() * (x[2] - x[3]);
    f[2] = (x[1] - 2.0 * x[2]).powi(2);
    f[3] = 10f64.sqrt() * (x[0] - x[3]).powi(2);
}
fn wood(x: &[f64], f: &mut [f64]) {
    f[0] = 10.0 * (x[1] - x[0] * x[0]);
    f[1] = 1.0 - x[0];
    f[2] = 90f64.sqrt() * (x[3] - x[2] * x[2]);
    f[3] = 1.0 - x[2];
    f[4] = 10f64.sqrt() * (x[1] + x[3] - 2.0);
    f[5] = (x[1] - x[3]) / 10f64.sqrt();
}
fn kowalik_osborne(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let u = KOWALIK_U[i];
        *fi = KOWALIK_Y[i] - x[0] * (u * u + u * x[1]) / (u * u + u * x[2] + x[3]);
    }
}
fn brown_dennis(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let t = (i + 1) as f64 / 5.0;
        *fi = (x[0] + t * x[1] - t.exp()).powi(2) + (x[2] + x[3] * t.sin() - t.cos()).powi(2);
    }
}
fn osborne1(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let t = 10.0 * i as f64;
        *fi = OSBORNE1_Y[i] - (x[0] + x[1] * (-t * x[3]).exp() + x[2] * (-t * x[4]).exp());
    }
}
fn biggs(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let t = 0.1 * (i + 1) as f64;
        let y = (-t).exp() - 5.0 * (-10.0 * t).exp() + 3.0 * (-4.0 * t).exp();
        *fi = x[2] * (-t * x[0]).exp() - x[3] * (-t * x[1]).exp() + x[5] * (-t * x[4]).exp() - y;
    }
}
fn osborne2(x: &[f64], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        let t = i as f64 / 10.0;
        *fi = OSBORNE2_Y[i]
            - (x[0] * (-t * x[4]).exp()
                + x[1] * (-(t - x[8]).powi(2) * x[5]).exp()
                + x[2] * (-(t - x[9]).powi(2) * x[6]).exp()
                + x[3] * (-(t - x[10]).powi(2) * x[7]).exp());
    }
}
fn watson(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    for i in 0..29 {
        let t = (i + 1) as f64 / 29.0;
        let mut s1 = 0.0;
        let mut tp = 1.0;
        for (j, &xj) in x.iter().enumerate().skip(1) {
            s1 += j as f64 * xj * tp;
            tp *= t;
        }
        let mut s2 = 0.0;
        let mut tp = 1.0;
        for &xj in x.iter().take(n) {
            s2 += xj * tp;
            tp *= t;
        }
        f[i] = s1 - s2 * s2 - 1.0;
    }
    f[29] = x[0];
    f[30] = x[1] - x[0] * x[0] - 1.0;
}
fn ext_rosenbrock(x: &[f64], f: &mut [f64]) {
    for i in 0..x.len() / 2 {
        f[2 * i] = 10.0 * (x[2 * i + 1] - x[2 * i] * x[2 * i]);
        f[2 * i + 1] = 1.0 - x[2 * i];
    }
}
fn ext_powell(x: &[f64], f: &mut [f64]) {
    for i in 0..x.len() / 4 {
        powell_singular(&x[4 * i..4 * i + 4], &mut f[4 * i..4 * i + 4]);
    }
}
fn penalty1(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let a = 1e-5f64.sqrt();
    for i in 0..n {
        f[i] = a * (x[i] - 1.0);
    }
    f[n] = x.iter().map(|v| v * v).sum::<f64>() - 0.25;
}
fn penalty2(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let a = 1e-5f64.sqrt();
    f[0] = x[0] - 0.2;
    for i in 1..n {
        let y = ((i + 1) as f64 / 10.0).exp() + (i as f64 / 10.0).exp();
        f[i] = a * ((x[i] / 10.0).exp() + (x[i - 1] / 10.0).exp() - y);
    }
    for i in n..2 * n - 1 {
        f[i] = a * ((x[i - n + 1] / 10.0).exp() - (-0.1f64).exp());
    }
    f[2 * n - 1] = x
        .iter()
        .enumerate()
        .map(|(j, v)| (n - j) as f64 * v * v)
        .sum::<f64>()
        - 1.0;
}
fn variably_dimensioned(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let s: f64 = x
        .iter()
        .enumerate()
        .map(|(j, v)| (j + 1) as f64 * (v - 1.0))
        .sum();
    for i in 0..n {
        f[i] = x[i] - 1.0;
    }
    f[n] = s;
    f[n + 1] = s * s;
}
fn trigonometric(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let sc: f64 = x.iter().map(|v| v.cos()).sum();
    for i in 0..n {
        f[i] = n as f64 - sc + (i + 1) as f64 * (1.0 - x[i].cos()) - x[i].sin();
    }
}
fn brown_almost_linear(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let s: f64 = x.iter().sum();
    for i in 0..n - 1 {
        f[i] = x[i] + s - (n + 1) as f64;
    }
    f[n - 1] = x.iter().product::<f64>() - 1.0;
}
fn discrete_bvp(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let h = 1.0 / (n + 1) as f64;
    for i in 0..n {
        let t = (i + 1) as f64 * h;
        let xm = if i > 0 { x[i - 1] } else { 0.0 };
        let xp = if i + 1 < n { x[i + 1] } else { 0.0 };
        f[i] = 2.0 * x[i] - xm - xp + h * h * (x[i] + t + 1.0).powi(3) / 2.0;
    }
}
fn discrete_integral(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let h = 1.0 / (n + 1) as f64;
    let t = |j: usize| (j + 1) as f64 * h;
    for i in 0..n {
        let s1: f64 = (0..=i).map(|j| t(j) * (x[j] + t(j) + 1.0).powi(3)).sum();
        let s2: f64 = (i + 1..n)
            .map(|j| (1.0 - t(j)) * (x[j] + t(j) + 1.0).powi(3))
            .sum();
        f[i] = x[i] + h * ((1.0 - t(i)) * s1 + t(i) * s2) / 2.0;
    }
}
fn broyden_tridiagonal(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    for i in 0..n {
        let xm = if i > 0 { x[i - 1] } else { 0.0 };
        let xp = if i + 1 < n { x[i + 1] } else { 0.0 };
        f[i] = (3.0 - 2.0 * x[i]) * x[i] - xm - 2.0 * xp + 1.0;
    }
}
fn broyden_banded(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    for i in 0..n {
        let lo = i.saturating_sub(5);
        let hi = (i + 1).min(n - 1);
        let s: f64 = (lo..=hi)
            .filter(|&j| j != i)
            .map(|j| x[j] * (1.0 + x[j]))
            .sum();
        f[i] = x[i] * (2.0 + 5.0 * x[i] * x[i]) + 1.0 - s;
    }
}
fn linear_full_rank(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let m = f.len();
    let s: f64 = x.iter().sum::<f64>() * 2.0 / m as f64;
    for (i, fi) in f.iter_mut().enumerate() {
        *fi = if i < n { x[i] } else { 0.0 } - s - 1.0;
    }
}
fn linear_rank1(x: &[f64], f: &mut [f64]) {
    let s: f64 = x.iter().enumerate().map(|(j, v)| (j + 1) as f64 * v).sum();
    for (i, fi) in f.iter_mut().enumerate() {
        *fi = (i + 1) as f64 * s - 1.0;
    }
}
fn linear_rank1_zero(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    let m = f.len();
    let s: f64 = (1..n - 1).map(|j| (j + 1) as f64 * x[j]).sum();
    for (i, fi) in f.iter_mut().enumerate() {
        *fi = if i == 0 || i == m - 1 {
            -1.0
        } else {
            i as f64 * s - 1.0
        };
    }
}
fn chebyquad(x: &[f64], f: &mut [f64]) {
    let n = x.len();
    for fi in f.iter_mut() {
        *fi = 0.0;
    }
    for &xj in x {
        let y = 2.0 * xj - 1.0;
        let (mut t0, mut t1) = (1.0, y);
        for fi in f.iter_mut() {
            *fi += t1 / n as f64;
            let t2 = 2.0 * y * t1 - t0;
            t0 = t1;
            t1 = t2;
        }
    }
    for (i, fi) in f.iter_mut().enumerate() {
        let k = i + 1;
        if k % 2 == 0 {
            *fi += 1.0 / ((k * k) as f64 - 1.0);
        }
    }
}

/// The 35 problems with their standard data.
pub fn problems() -> Vec<Mgh> {
    let p = |id, name, n, m, x0: Vec<f64>, fstar: Vec<(f64, u32)>, f: Fun| Mgh {
        id,
        name,
        n,
        m,
        x0,
        fstar,
        f,
    };
    let n10 = 10;
    let h = 1.0 / (n10 + 1) as f64;
    let bvp_x0: Vec<f64> = (1..=n10)
        .map(|j| j as f64 * h * (j as f64 * h - 1.0))
        .collect();
    let (lm, ln) = (10.0, 5.0);
    vec![
        p(
            1,
            "Rosenbrock",
            2,
            2,
            vec![-1.2, 1.0],
            vec![(0.0, 0)],
            rosenbrock,
        ),
        p(
            2,
            "Freudenstein-Roth",
            2,
            2,
            vec![0.5, -2.0],
            vec![(0.0, 0), (48.9842, 6)],
            freudenstein_roth,
        ),
        p(
            3,
            "Powell badly scaled",
            2,
            2,
            vec![0.0, 1.0],
            vec![(0.0, 0)],
            powell_badly_scaled,
        ),
        p(
            4,
            "Brown badly scaled",
            2,
            3,
            vec![1.0, 1.0],
            vec![(0.0, 0)],
            brown_badly_scaled,
        ),
        p(5, "Beale", 2, 3, vec![1.0, 1.0], vec![(0.0, 0)], beale),
        p(
            6,
            "Jennrich-Sampson",
            2,
            10,
            vec![0.3, 0.4],
            vec![(124.362, 6)],
            jennrich_sampson,
        ),
        p(
            7,
            "Helical valley",
            3,
            3,
            vec![-1.0, 0.0, 0.0],
            vec![(0.0, 0)],
            helical_valley,
        ),
        p(8, "Bard", 3, 15, vec![1.0; 3], vec![(8.21487e-3, 6)], bard),
        p(
            9,
            "Gaussian",
            3,
            15,
            vec![0.4, 1.0, 0.0],
            vec![(1.12793e-8, 6)],
            gaussian,
        ),
        p(
            10,
            "Meyer",
            3,
            16,
            vec![0.02, 4000.0, 250.0],
            vec![(87.9458, 6)],
            meyer,
        ),
        p(
            11,
            "Gulf R&D",
            3,
            99,
            vec![5.0, 2.5, 0.15],
            vec![(0.0, 0)],
            gulf,
        ),
        p(
            12,
            "Box 3-D",
            3,
            10,
            vec![0.0, 10.0, 20.0],
            vec![(0.0, 0)],
            box3d,
        ),
        p(
            13,
            "Powell singular",
            4,
            4,
            vec![3.0, -1.0, 0.0, 1.0],
            vec![(0.0, 0)],
            powell_singular,
        ),
        p(
            14,
            "Wood",
            4,
            6,
            vec![-3.0, -1.0, -3.0, -1.0],
            vec![(0.0, 0)],
            wood,
        ),
        p(
            15,
            "Kowalik-Osborne",
            4,
            11,
            vec![0.25, 0.39, 0.415, 0.39],
            vec![(3.07505e-4, 6)],
            kowalik_osborne,
        ),
        p(
            16,
            "Brown-Dennis",
            4,
            20,
            vec![25.0, 5.0, -5.0, -1.0],
            vec![(85822.2, 6)],
            brown_dennis,
        ),
        p(
            17,
            "Osborne 1",
            5,
            33,
            vec![0.5, 1.5, -1.0, 0.01, 0.02],
            vec![(5.46489e-5, 6)],
            osborne1,
        ),
        p(
            18,
            "Biggs EXP6",
            6,
            13,
            vec![1.0, 2.0, 1.0, 1.0, 1.0, 1.0],
            vec![(0.0, 0), (5.65565e-3, 6)],
            biggs,
        ),
        p(
            19,
            "Osborne 2",
            11,
            65,
            vec![1.3, 0.65, 0.65, 0.7, 0.6, 3.0, 5.0, 7.0, 2.0, 4.5, 5.5],
            vec![(4.01377e-2, 6)],
            osborne2,
        ),
        p(
            20,
            "Watson",
            6,
            31,
            vec![0.0; 6],
            vec![(2.28767e-3, 6)],
            watson,
        ),
        p(
            21,
            "Ext. Rosenbrock",
            10,
            10,
            [-1.2, 1.0].repeat(5),
            vec![(0.0, 0)],
            ext_rosenbrock,
        ),
        p(
            22,
            "Ext. Powell singular",
            12,
            12,
            [3.0, -1.0, 0.0, 1.0].repeat(3),
            vec![(0.0, 0)],
            ext_powell,
        ),
        p(
            23,
            "Penalty I",
            10,
            11,
            (1..=10).map(f64::from).collect(),
            vec![(7.08765e-5, 6)],
            penalty1,
        ),
        p(
            24,
            "Penalty II",
            10,
            20,
            vec![0.5; 10],
            vec![(2.93660e-4, 6)],
            penalty2,
        ),
        p(
            25,
            "Variably dimensioned",
            10,
            12,
            (1..=10).map(|j| 1.0 - j as f64 / 10.0).collect(),
            vec![(0.0, 0)],
            variably_dimensioned,
        ),
        p(
            26,
            "Trigonometric",
            10,
            10,
            vec![0.1; 10],
            vec![(0.0, 0)],
            trigonometric,
        ),
        p(
            27,
            "Brown almost-linear",
            10,
            10,
            vec![0.5; 10],
            vec![(0.0, 0), (1.0, 0)],
            brown_almost_linear,
        ),
        p(
            28,
            "Discrete BVP",
            10,
            10,
            bvp_x0.clone(),
            vec![(0.0, 0)],
            discrete_bvp,
        ),
        p(
            29,
            "Discrete integral eq.",
            10,
            10,
            bvp_x0,
            vec![(0.0, 0)],
            discrete_integral,
        ),
        p(
            30,
            "Broyden tridiagonal",
            10,
            10,
            vec![-1.0; 10],
            vec![(0.0, 0)],
            broyden_tridiagonal,
        ),
        p(
            31,
            "Broyden banded",
            10,
            10,
            vec![-1.0; 10],
            vec![(0.0, 0)],
            broyden_banded,
        ),
        p(
            32,
            "Linear full rank",
            5,
            10,
            vec![1.0; 5],
            vec![(lm - ln, 0)],
            linear_full_rank,
        ),
        p(
            33,
            "Linear rank 1",
            5,
            10,
            vec![1.0; 5],
            vec![(lm * (lm - 1.0) / (2.0 * (2.0 * lm + 1.0)), 0)],
            linear_rank1,
        ),
        p(
            34,
            "Linear rank 1 zero c/r",
            5,
            10,
            vec![1.0; 5],
            vec![((lm * lm + 3.0 * lm - 6.0) / (2.0 * (2.0 * lm - 3.0)), 0)],
            linear_rank1_zero,
        ),
        p(
            35,
            "Chebyquad",
            8,
            8,
            (1..=8).map(|j| j as f64 / 9.0).collect(),
            vec![(3.51687e-3, 6)],
            chebyquad,
        ),
    ]
}

/// Each function's residuals at a point where the paper gives the value:
/// guards the transcription (exact minimisers with f = 0, and f(x0) values
/// computable by hand).
#[test]
fn mgh_functions_vanish_at_known_minimisers() {
    let all = problems();
    let at = |id: usize, x: &[f64]| -> f64 {
        let p = &all[id - 1];
        let mut f = vec![0.0; p.m];
        (p.f)(x, &mut f);
        f.iter().map(|v| v * v).sum()
    };
    assert!(at(1, &[1.0, 1.0]) == 0.0);
    assert!(at(2, &[5.0, 4.0]) == 0.0);
    assert!(at(4, &[1e6, 2e-6]) == 0.0);
    assert!(at(5, &[3.0, 0.5]) == 0.0);
    assert!(at(7, &[1.0, 0.0, 0.0]) == 0.0);
    assert!(at(11, &[50.0, 25.0, 1.5]) < 1e-28);
    assert!(at(12, &[1.0, 10.0, 1.0]) < 1e-30);
    assert!(at(14, &[1.0; 4]) == 0.0);
    assert!(at(18, &[1.0, 10.0, 1.0, 5.0, 4.0, 3.0]) < 1e-30);
    assert!(at(21, &[1.0; 10]) == 0.0);
    assert!(at(25, &[1.0; 10]) == 0.0);
    assert!(at(27, &[1.0; 10]) == 0.0);
    assert!((at(27, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 11.0]) - 1.0).abs() < 1e-15);
    // Rosenbrock at x0: f = (10(1 − 1.44))² + 2.2² = 24.2 (MGH).
    assert!((at(1, &[-1.2, 1.0]) - 24.2).abs() < 1e-12);
    // Linear full rank at the minimiser x = −1: f = m − n.
    assert!((at(32, &[-1.0; 5]) - 5.0).abs() < 1e-12);
    // Chebyquad n = 2 at its exact root (1/2 ± 1/(2√3)) would vanish for m = 2:
    // here check the integral terms with x = all 0.5 (T_k(0) pattern).
    let mut f = vec![0.0; 8];
    chebyquad(&[0.5; 8], &mut f);
    // T_k(0) = 0 for odd k, (−1)^{k/2} for even k; plus 1/(k²−1).
    assert!((f[1] - (-1.0 + 1.0 / 3.0)).abs() < 1e-15);
    assert!((f[3] - (1.0 + 1.0 / 15.0)).abs() < 1e-15);
    assert!(f[0].abs() < 1e-15 && f[2].abs() < 1e-15);
}

/// Settings for the MGH runs: NL2SOL's internal tolerances
/// (`RFCTOL` 1e-10, `XCTOL` √ε, `XFTOL` 100ε, `AFCTOL` 1e-20), central
/// differences with relative step 1e-7, generous limits.
fn mgh_settings() -> Settings {
    Settings {
        convergence_tolerance: 1e-10,
        x_conv_tol: f64::EPSILON.sqrt(),
        false_conv_tol: 100.0 * f64::EPSILON,
        fd_step: 1e-7,
        jacobian: JacobianMethod::CentralDifference,
        max_iterations: 2000,
        max_function_evaluations: 10_000,
        compute_statistics: false,
        ..Settings::default()
    }
}

/// Run all 35; returns (solved, median total evaluations, unsolved ids),
/// printing the table when asked.
fn run_all(settings: &Settings, table: bool) -> (usize, f64, Vec<usize>) {
    let mut solved = 0;
    let mut evals = Vec::new();
    let mut failed = Vec::new();
    if table {
        println!(
            "{:>2} {:<24} {:>15} {:>13} {:>6} {:>5}  outcome",
            "#", "function", "f", "f*", "evals", "iter"
        );
    }
    for p in problems() {
        let rep = minimize(&p, &p.x0, &Bounds::unbounded(p.n), settings).unwrap();
        let f = 2.0 * rep.cost.unwrap();
        let which = p.solved(f);
        let tag = match which {
            Some(0) => "solved",
            Some(_) => "solved (local)",
            None if p.id == 26 && (f / 2.79506e-5 - 1.0).abs() < 5e-6 => {
                "NOT solved (local min of the literature, not in the paper)"
            }
            None => "NOT solved",
        };
        if which.is_some() {
            solved += 1;
        } else {
            failed.push(p.id);
        }
        evals.push(rep.evaluations.total());
        if table {
            println!(
                "{:>2} {:<24} {:>15.9e} {:>13.6e} {:>6} {:>5}  {tag}, {:?}",
                p.id,
                p.name,
                f,
                p.fstar[which.unwrap_or(0)].0,
                rep.evaluations.total(),
                rep.iterations,
                rep.termination
            );
        }
    }
    (solved, median(&mut evals), failed)
}

/// All 35 functions from the standard starts, central and forward
/// differences: 35/35 each. Without the absolute floor of the initial trust
/// radius the trigonometric function (26) ended in its local minimum
/// 2.79506e-5, which the paper does not list; the test guards that.
#[test]
fn mgh_all_35_reach_a_listed_minimum() {
    let central = mgh_settings();
    let forward = Settings {
        jacobian: JacobianMethod::ForwardDifference,
        ..mgh_settings()
    };
    let (sc, mc, fc) = run_all(&central, true);
    let (sf, mf, ff) = run_all(&forward, false);
    println!("central: solved {sc}/35, median evaluations {mc}, not solved {fc:?}");
    println!("forward: solved {sf}/35, median evaluations {mf}, not solved {ff:?}");
    assert!(sc >= 35, "central: {fc:?}");
    assert!(sf >= 35, "forward: {ff:?}");
}

/// The deck settings of `scripts/nist-decks` (`x_conv_tol` left at Dakota's
/// 1e-5; forward or central differences, step 1e-7,
/// `convergence_tolerance` 1e-10; the final statistics Jacobian counted, as
/// in the decks). Issue 3's target is ≥ 32 of the functions and a median
/// evaluation count no higher than Dakota's on the same decks (79 forward,
/// 141 central, `docs/nist.md`); measured 35/35 with medians 69 and 127
/// (the trigonometric function, 26, needs the floor of the initial radius,
/// as above).
#[test]
fn mgh_deck_settings() {
    let tight = deck_tight();
    let central = Settings {
        jacobian: JacobianMethod::CentralDifference,
        ..tight.clone()
    };
    let (s, m, failed) = run_all(&tight, std::env::var_os("OPTIM_TABLE").is_some());
    let (sc, mc, failed_c) = run_all(&central, false);
    println!("deck settings: solved {s}/35, median evaluations {m}, not solved {failed:?}");
    println!(
        "deck settings, central: solved {sc}/35, median evaluations {mc}, not solved {failed_c:?}"
    );
    assert!(s >= 35, "{failed:?}");
    assert!(sc >= 35, "{failed_c:?}");
    assert!(m <= 79.0, "forward median {m}");
    assert!(mc <= 141.0, "central median {mc}");
}

/// Watson with n = 12 (issue 13): Dakota 6.24's NL2SOL took 169
/// evaluations on the issue's decks; the built-in solver must stay within
/// twice that with the deck settings and reach the minimum 4.72238e-10. It
/// ends in false convergence at the minimum, not on a plateau, so no second
/// attempt runs (`lm::second_chance`): 149 evaluations (338 with one).
#[test]
fn watson_12_within_twice_dakota() {
    let mut p = problems().into_iter().find(|p| p.id == 20).unwrap();
    p.n = 12;
    p.x0 = vec![0.0; 12];
    p.fstar = vec![(4.72238e-10, 6)];
    let rep = minimize(&p, &p.x0, &Bounds::unbounded(12), &deck_tight()).unwrap();
    let f = 2.0 * rep.cost.unwrap();
    assert!(p.solved(f).is_some(), "f = {f:e}");
    let total = rep.evaluations.total();
    assert!(total <= 2 * 169, "{total} evaluations, Dakota 169");
    // No second attempt at a minimum that is not a plateau (149 measured).
    assert!(total <= 169, "{total} evaluations: a second attempt ran?");
}
