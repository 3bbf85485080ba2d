//! The exact P and S branches of the infinite lattice along one direction: the mode of each
//! wave vector k, the branch cut-offs (largest ω up to the Brillouin-zone edge), k(ω) and the
//! group velocity dω/dk. Used by the dispersion study and the reproduction to compare
//! measured and exact dispersion.

use serde::Serialize;

use num_complex::Complex;

use super::{LatticeParams, Modes};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Which wave.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Wave {
    P,
    S,
}

impl Wave {
    /// "P" or "S".
    pub fn name(self) -> &'static str {
        match self {
            Wave::P => "P",
            Wave::S => "S",
        }
    }
}

/// The exact branches of a lattice along one direction.
#[derive(Debug, Clone)]
pub struct Branches {
    params: LatticeParams,
    /// Direction (rad from +x).
    pub angle: f64,
    /// Zone edge along it (1/mm).
    pub k_edge: f64,
    /// ω of P and S on the grid k_edge·i/BRANCH_GRID, i = 1…BRANCH_GRID (computed once, on
    /// first use: cut-offs and k(ω) both need it).
    grid: std::sync::OnceLock<[Vec<f64>; 2]>,
    /// The refined (cut-off, k) of P and S, computed once.
    peaks: std::sync::OnceLock<[(f64, f64); 2]>,
}

/// Grid used to follow a branch from 0 to the zone edge (brackets for the cut-off, refined by
/// golden-section search, and for k(ω), refined by bisection).
const BRANCH_GRID: usize = 128;

impl Branches {
    /// Branches along `angle` (radians from +x).
    pub fn new(params: LatticeParams, angle: f64) -> Branches {
        let sixty = std::f64::consts::FRAC_PI_3;
        let rel = (angle - std::f64::consts::FRAC_PI_6).rem_euclid(sixty);
        let delta = if rel > 0.5 * sixty { rel - sixty } else { rel };
        let k_m = TWO_PI / (3f64.sqrt() * params.d);
        Branches {
            params,
            angle,
            k_edge: k_m / delta.cos(),
            grid: std::sync::OnceLock::new(),
            peaks: std::sync::OnceLock::new(),
        }
    }

    /// The branch `wave` on the grid (index i − 1 holds k = k_edge·i/BRANCH_GRID).
    fn grid(&self, wave: Wave) -> &[f64] {
        let g = self.grid.get_or_init(|| {
            let k = |i: usize| self.k_edge * i as f64 / BRANCH_GRID as f64;
            [
                (1..=BRANCH_GRID)
                    .map(|i| self.omega(Wave::P, k(i)))
                    .collect(),
                (1..=BRANCH_GRID)
                    .map(|i| self.omega(Wave::S, k(i)))
                    .collect(),
            ]
        });
        match wave {
            Wave::P => &g[0],
            Wave::S => &g[1],
        }
    }

    /// The three modes at wave number `k` (1/mm) along the direction and the index of the
    /// P-like one: the mode whose displacement is most nearly parallel to k.
    fn classified(&self, k: f64) -> (Modes, usize) {
        let (c, s) = (self.angle.cos(), self.angle.sin());
        let m = self.params.modes(k * c, k * s);
        let mut frac = [0.0f64; 3];
        for j in 0..3 {
            let (ux, uy) = (m.vectors[(0, j)], m.vectors[(1, j)]);
            let along: Complex<f64> = ux * c + uy * s;
            let tot = ux.norm_sqr() + uy.norm_sqr();
            frac[j] = if tot > 0.0 {
                along.norm_sqr() / tot
            } else {
                0.0
            };
        }
        let mut p = 0;
        for j in 1..3 {
            if frac[j] > frac[p] {
                p = j;
            }
        }
        (m, p)
    }

    /// ω (rad/µs) of `wave` at wave number `k` (1/mm) along the direction.
    pub fn omega(&self, wave: Wave, k: f64) -> f64 {
        let (m, p) = self.classified(k);
        match wave {
            Wave::P => m.omega[p],
            // Ascending order: the first mode that is not P is the lower of the other two.
            Wave::S => m.omega[if p == 0 { 1 } else { 0 }],
        }
    }

    /// The two non-P frequencies (rad/µs) at `k`, ascending: the lower S branch and the
    /// upper (optical) one.
    pub fn non_p_omegas(&self, k: f64) -> [f64; 2] {
        let (m, p) = self.classified(k);
        let mut o = (0..3).filter(|&j| j != p).map(|j| m.omega[j]);
        let (a, b) = (o.next().unwrap_or(f64::NAN), o.next().unwrap_or(f64::NAN));
        [a.min(b), a.max(b)]
    }

    /// Largest ω on the grid from 0 to the zone edge (rad/µs) and the grid index it is at.
    fn top(&self, wave: Wave) -> (f64, usize) {
        let mut best = (0.0, 0);
        for (i, &w) in self.grid(wave).iter().enumerate() {
            if w > best.0 {
                best = (w, i + 1);
            }
        }
        best
    }

    /// The branch's cut-off (rad/µs): its largest ω along the direction.
    pub fn cutoff(&self, wave: Wave) -> f64 {
        self.peak(wave).0
    }

    /// The cut-off and the wave number (1/mm) where the branch reaches it.
    fn peak(&self, wave: Wave) -> (f64, f64) {
        let p = self
            .peaks
            .get_or_init(|| [self.find_peak(Wave::P), self.find_peak(Wave::S)]);
        match wave {
            Wave::P => p[0],
            Wave::S => p[1],
        }
    }

    fn find_peak(&self, wave: Wave) -> (f64, f64) {
        let (w, imax) = self.top(wave);
        if imax == BRANCH_GRID {
            return (w, self.k_edge); // rising all the way: the top is at the zone edge
        }
        // Golden-section search for the maximum between the grid's neighbours of the top.
        let k_at = |i: usize| self.k_edge * i as f64 / BRANCH_GRID as f64;
        let (mut a, mut b) = (k_at(imax - 1), k_at(imax + 1));
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (self.omega(wave, c), self.omega(wave, d));
        for _ in 0..60 {
            if fc > fd {
                b = d;
                d = c;
                fd = fc;
                c = b - g * (b - a);
                fc = self.omega(wave, c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + g * (b - a);
                fd = self.omega(wave, d);
            }
        }
        if w >= fc.max(fd) {
            (w, k_at(imax))
        } else if fc > fd {
            (fc, c)
        } else {
            (fd, d)
        }
    }

    /// The smallest k (1/mm) with ω(k) = `omega` on the rising part of the branch, or `None`
    /// at or above the cut-off.
    pub fn k_of(&self, wave: Wave, omega: f64) -> Option<f64> {
        if !(omega.is_finite() && omega > 0.0) {
            return None;
        }
        let (_, imax) = self.top(wave);
        let (cut, k_peak) = self.peak(wave);
        if omega >= cut {
            return None;
        }
        let k_at = |i: usize| self.k_edge * i as f64 / BRANCH_GRID as f64;
        let grid = self.grid(wave);
        // Bracket on the rising part: the first grid point at or above ω, or, when ω lies
        // between the grid's top and the refined cut-off, the peak itself.
        let (mut a, mut b) = match (1..=imax).find(|&i| grid[i - 1] >= omega) {
            Some(hi) => (k_at(hi - 1), k_at(hi)),
            None => (k_at(imax - 1), k_peak),
        };
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            if self.omega(wave, m) < omega {
                a = m;
            } else {
                b = m;
            }
        }
        Some(0.5 * (a + b))
    }

    /// Group velocity dω/dk (km/s) at wave number `k` (central difference, step 1e-5·k_edge).
    pub fn group_velocity(&self, wave: Wave, k: f64) -> f64 {
        let h = 1e-5 * self.k_edge;
        let lo = (k - h).max(0.0);
        let hi = (k + h).min(self.k_edge);
        (self.omega(wave, hi) - self.omega(wave, lo)) / (hi - lo)
    }
}
