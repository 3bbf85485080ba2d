//! The force and leapfrog kernel: one pass over the lattice per time step.
//!
//! For each node, the forces and the moment of its six bonds (Eqs. 45–50, docs/physics.md):
//! ```text
//! u_n = (u_i − u_j)·n,   u_s = (u_i − u_j)·s + (d/2)(θ_i + θ_j),   s = (−n_y, n_x)
//! F_i = −(Kn u_n n + Ks u_s s),   M_i = −Ks u_s d/2
//! ```
//! then Cundall's non-viscous damping per degree of freedom (Eq. 57), written as
//! `G ← G (1 − ζ sgn(G) sgn(v + G Δt/(2m)))`, which equals `G − ζ|G| sgn(…)` and leaves G
//! bit-for-bit unchanged at ζ = 0; then the leapfrog update (Eqs. 51–54)
//! `v ← decay (v + G Δt/m)`, `u' = u + v Δt`, where `decay = exp(−γΔt)` is 1 outside a sponge.
//!
//! Each node gathers from its neighbours and writes only its own slots, so rows can be processed
//! in any order or in parallel with bit-identical results. Interior runs (all six bonds) use a
//! branch-free loop over contiguous slices that the compiler vectorises; boundary nodes use the
//! same arithmetic with each bond multiplied by 1.0 or 0.0, so a node gives the same bits on
//! either path.

use crate::lattice::SQRT3_2;

/// Constants of the kernel.
#[derive(Debug, Clone, Copy)]
pub struct KernelConsts {
    pub kn: f64,
    pub ks: f64,
    /// d/2 (mm).
    pub hd: f64,
    pub dt: f64,
    pub zeta: f64,
}

/// Read-only inputs of a sweep.
pub struct Inputs<'a> {
    pub ux: &'a [f64],
    pub uy: &'a [f64],
    pub th: &'a [f64],
    /// Δt/m per node (0 for fixed nodes and non-nodes).
    pub dtm: &'a [f64],
    /// Δt/I per node.
    pub dti: &'a [f64],
    /// Velocity decay per step (1 outside sponges).
    pub decay: &'a [f64],
    pub mask: &'a [u8],
}

/// Writable outputs for one row: the velocities (in place) and the next displacements.
pub struct RowOut<'a> {
    pub vx: &'a mut [f64],
    pub vy: &'a mut [f64],
    pub w: &'a mut [f64],
    pub ux: &'a mut [f64],
    pub uy: &'a mut [f64],
    pub th: &'a mut [f64],
}

/// Bond-sum accumulators of one node, from which forces and moment follow.
/// The `w` weights (1.0 or 0.0) switch bonds on or off; multiplying by 1.0 is exact.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn node_forces(
    k: &KernelConsts,
    uxi: f64,
    uyi: f64,
    thi: f64,
    nx: &[f64; 6],
    ny: &[f64; 6],
    nt: &[f64; 6],
    w: &[f64; 6],
) -> (f64, f64, f64) {
    const C: f64 = SQRT3_2;
    let hd = k.hd;
    let dx = [
        uxi - nx[0],
        uxi - nx[1],
        uxi - nx[2],
        uxi - nx[3],
        uxi - nx[4],
        uxi - nx[5],
    ];
    let dy = [
        uyi - ny[0],
        uyi - ny[1],
        uyi - ny[2],
        uyi - ny[3],
        uyi - ny[4],
        uyi - ny[5],
    ];
    let ts = [
        thi + nt[0],
        thi + nt[1],
        thi + nt[2],
        thi + nt[3],
        thi + nt[4],
        thi + nt[5],
    ];
    let un0 = w[0] * dx[0];
    let us0 = w[0] * (dy[0] + hd * ts[0]);
    let un1 = w[1] * (0.5 * dx[1] + C * dy[1]);
    let us1 = w[1] * (-C * dx[1] + 0.5 * dy[1] + hd * ts[1]);
    let un2 = w[2] * (-0.5 * dx[2] + C * dy[2]);
    let us2 = w[2] * (-C * dx[2] - 0.5 * dy[2] + hd * ts[2]);
    let un3 = w[3] * (-dx[3]);
    let us3 = w[3] * (-dy[3] + hd * ts[3]);
    let un4 = w[4] * (-0.5 * dx[4] - C * dy[4]);
    let us4 = w[4] * (C * dx[4] - 0.5 * dy[4] + hd * ts[4]);
    let un5 = w[5] * (0.5 * dx[5] - C * dy[5]);
    let us5 = w[5] * (C * dx[5] + 0.5 * dy[5] + hd * ts[5]);
    // Σ u_n n_x, Σ u_n n_y, Σ u_s n_x, Σ u_s n_y, Σ u_s.
    let a = (un0 - un3) + 0.5 * ((un1 - un2) + (un5 - un4));
    let b = C * ((un1 + un2) - (un4 + un5));
    let c = (us0 - us3) + 0.5 * ((us1 - us2) + (us5 - us4));
    let d = C * ((us1 + us2) - (us4 + us5));
    let e = (us0 + us1 + us2) + (us3 + us4 + us5);
    (-k.kn * a + k.ks * d, -k.kn * b - k.ks * c, -k.ks * hd * e)
}

/// `a·b + c` with one rounding. Every path uses it, so all instruction sets give the same bits
/// (on an x86 CPU without FMA the baseline path calls the C library's correctly rounded
/// software `fma`, which is slow but exact; see docs/performance.md).
#[inline(always)]
fn fma(a: f64, b: f64, c: f64) -> f64 {
    a.mul_add(b, c)
}

/// Coefficients of the interior stencil, derived once from [`KernelConsts`].
///
/// With all six bonds present, the bond sums of [`node_forces`] pair each bond with its
/// opposite (directions b and b+3). For the pair along (c, s), with neighbour sums
/// `S = f_b + f_{b+3}` and differences `D = f_b − f_{b+3}` of each field f,
/// ```text
/// F_x = −(2u_x − S_x)(Kn c² + Ks s²) − (2u_y − S_y) cs (Kn − Ks) + Ks (d/2) s D_θ
/// F_y = −(2u_x − S_x) cs (Kn − Ks) − (2u_y − S_y)(Kn s² + Ks c²) − Ks (d/2) c D_θ
/// M   = −Ks (d/2) (s D_x − c D_y + (d/2)(2θ + S_θ))
/// ```
/// The node's own rotation drops out of the forces. Summed over the pairs (1, 0),
/// (½, √3/2), (−½, √3/2) this needs about half the arithmetic of six separate bonds.
#[derive(Debug, Clone, Copy)]
pub struct Stencil {
    /// The constants it was derived from (for the six-bond form at boundary nodes).
    pub k: KernelConsts,
    kn: f64,
    ks: f64,
    /// (Kn + 3Ks)/4 and (3Kn + Ks)/4.
    a1: f64,
    a2: f64,
    /// (√3/4)(Kn − Ks).
    b: f64,
    /// Ks d/2, Ks (d/2)(√3/2), Ks (d/2)².
    kh: f64,
    khc: f64,
    khh: f64,
    /// 1 − ζ and 1 + ζ.
    damp_less: f64,
    damp_more: f64,
    dt: f64,
}

impl Stencil {
    pub fn new(k: &KernelConsts) -> Stencil {
        Stencil {
            k: *k,
            kn: k.kn,
            ks: k.ks,
            a1: 0.25 * (k.kn + 3.0 * k.ks),
            a2: 0.25 * (3.0 * k.kn + k.ks),
            b: 0.5 * SQRT3_2 * (k.kn - k.ks),
            kh: k.ks * k.hd,
            khc: k.ks * k.hd * SQRT3_2,
            khh: k.ks * k.hd * k.hd,
            damp_less: 1.0 - k.zeta,
            damp_more: 1.0 + k.zeta,
            dt: k.dt,
        }
    }

    /// Forces and moment on a node with all six bonds, from its own values `c = (u_x, u_y, θ)`
    /// and its neighbours' `e` (east, b = 0), `ne` (b = 1), `nw` (b = 2), `w` (b = 3),
    /// `sw` (b = 4), `se` (b = 5).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn forces(
        &self,
        c: [f64; 3],
        e: [f64; 3],
        ne: [f64; 3],
        nw: [f64; 3],
        w: [f64; 3],
        sw: [f64; 3],
        se: [f64; 3],
    ) -> (f64, f64, f64) {
        let [ux, uy, th] = c;
        // Pair 0 (E, W), pair 1 (NE, SW), pair 2 (NW, SE).
        let (sx0, sy0, st0) = (e[0] + w[0], e[1] + w[1], e[2] + w[2]);
        let (dy0, dt0) = (e[1] - w[1], e[2] - w[2]);
        let (sx1, sy1, st1) = (ne[0] + sw[0], ne[1] + sw[1], ne[2] + sw[2]);
        let (dx1, dy1, dt1) = (ne[0] - sw[0], ne[1] - sw[1], ne[2] - sw[2]);
        let (sx2, sy2, st2) = (nw[0] + se[0], nw[1] + se[1], nw[2] + se[2]);
        let (dx2, dy2, dt2) = (nw[0] - se[0], nw[1] - se[1], nw[2] - se[2]);
        let x0 = fma(2.0, ux, -sx0);
        let y0 = fma(2.0, uy, -sy0);
        let x12 = fma(4.0, ux, -(sx1 + sx2));
        let y12 = fma(4.0, uy, -(sy1 + sy2));
        let fx = fma(
            -self.kn,
            x0,
            fma(
                -self.a1,
                x12,
                fma(self.b, sy1 - sy2, self.khc * (dt1 + dt2)),
            ),
        );
        let dt012 = fma(0.5, dt1 - dt2, dt0);
        let fy = fma(
            -self.ks,
            y0,
            fma(-self.a2, y12, fma(self.b, sx1 - sx2, -self.kh * dt012)),
        );
        let rot = fma(SQRT3_2, dx1 + dx2, fma(-0.5, dy1 - dy2, -dy0));
        let tsum = fma(6.0, th, st0 + (st1 + st2));
        let m = fma(-self.kh, rot, -self.khh * tsum);
        (fx, fy, m)
    }

    /// Cundall's damping of one generalised force: `G (1 − ζ sgn(G) sgn(p))` with
    /// `p = v + GΔt/2m`, as a choice among 1 − ζ, 1 + ζ (by the sign bits of G and p) and 1
    /// (p = 0). G = ±0 needs no case of its own: every factor is ≥ 0, so G·factor keeps G's
    /// zero. The same bits as the product of signs, with no sign function in the loop.
    #[inline(always)]
    fn damp(&self, g: f64, v: f64, dtm: f64) -> f64 {
        let p = fma(0.5 * g, dtm, v);
        let differ = ((g.to_bits() ^ p.to_bits()) as i64) < 0;
        let f = if differ {
            self.damp_more
        } else {
            self.damp_less
        };
        let f = if p == 0.0 { 1.0 } else { f };
        g * f
    }

    /// Damping and leapfrog update of one degree of freedom; returns (v', u').
    #[inline(always)]
    fn advance<const DAMPED: bool>(
        &self,
        g: f64,
        v: f64,
        u: f64,
        dtm: f64,
        decay: f64,
    ) -> (f64, f64) {
        let g = if DAMPED { self.damp(g, v, dtm) } else { g };
        let v = fma(g, dtm, v) * decay;
        (v, fma(v, self.dt, u))
    }
}

/// One field's three rows around an interior run of `n` nodes: `up[i]`, `up[i + 1]` are the
/// NW and NE neighbours of node i, `mid[i]`, `mid[i + 1]`, `mid[i + 2]` its W neighbour, itself
/// and its E neighbour, `dn[i]`, `dn[i + 1]` its SW and SE neighbours.
#[derive(Clone, Copy)]
struct Rows<'a> {
    up: &'a [f64],
    mid: &'a [f64],
    dn: &'a [f64],
}

impl<'a> Rows<'a> {
    #[inline(always)]
    fn new(f: &'a [f64], a: usize, n: usize, up: usize, dn: usize) -> Rows<'a> {
        Rows {
            up: &f[up..][..n + 1],
            mid: &f[a - 1..][..n + 2],
            dn: &f[dn..][..n + 1],
        }
    }
}

/// A contiguous run of nodes in one row with all six bonds present.
///
/// `a` is the global padded index of the first node, `la` its index in the row-local output
/// slices, `n` the run length, `off` the neighbour offsets for this row's shift.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn interior_run<const DAMPED: bool>(
    st: &Stencil,
    inp: &Inputs,
    out: &mut RowOut,
    a: usize,
    la: usize,
    n: usize,
    off: &[isize; 6],
) {
    // off[2] is NW, off[4] is SW (see Lattice::offsets).
    let up = (a as isize + off[2]) as usize;
    let dn = (a as isize + off[4]) as usize;
    interior_kernel::<DAMPED>(
        st,
        Rows::new(inp.ux, a, n, up, dn),
        Rows::new(inp.uy, a, n, up, dn),
        Rows::new(inp.th, a, n, up, dn),
        [&inp.dtm[a..][..n], &inp.dti[a..][..n], &inp.decay[a..][..n]],
        &mut out.vx[la..][..n],
        &mut out.vy[la..][..n],
        &mut out.w[la..][..n],
        &mut out.ux[la..][..n],
        &mut out.uy[la..][..n],
        &mut out.th[la..][..n],
    );
}

/// The vectorisable loop. The outputs are separate `&mut` arguments so that the compiler knows
/// they alias nothing (a struct of slices loses that), which is what lets it vectorise.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn interior_kernel<const DAMPED: bool>(
    st: &Stencil,
    x: Rows,
    y: Rows,
    t: Rows,
    coef: [&[f64]; 3],
    vx: &mut [f64],
    vy: &mut [f64],
    vw: &mut [f64],
    ox: &mut [f64],
    oy: &mut [f64],
    ot: &mut [f64],
) {
    let n = vx.len();
    let (xu, xm, xd) = (&x.up[..n + 1], &x.mid[..n + 2], &x.dn[..n + 1]);
    let (yu, ym, yd) = (&y.up[..n + 1], &y.mid[..n + 2], &y.dn[..n + 1]);
    let (tu, tm, td) = (&t.up[..n + 1], &t.mid[..n + 2], &t.dn[..n + 1]);
    let (dtm, dti, dec) = (&coef[0][..n], &coef[1][..n], &coef[2][..n]);
    let (vy, vw, ox, oy, ot) = (
        &mut vy[..n],
        &mut vw[..n],
        &mut ox[..n],
        &mut oy[..n],
        &mut ot[..n],
    );
    for i in 0..n {
        let c = [xm[i + 1], ym[i + 1], tm[i + 1]];
        let (fx, fy, m) = st.forces(
            c,
            [xm[i + 2], ym[i + 2], tm[i + 2]],
            [xu[i + 1], yu[i + 1], tu[i + 1]],
            [xu[i], yu[i], tu[i]],
            [xm[i], ym[i], tm[i]],
            [xd[i], yd[i], td[i]],
            [xd[i + 1], yd[i + 1], td[i + 1]],
        );
        (vx[i], ox[i]) = st.advance::<DAMPED>(fx, vx[i], c[0], dtm[i], dec[i]);
        (vy[i], oy[i]) = st.advance::<DAMPED>(fy, vy[i], c[1], dtm[i], dec[i]);
        (vw[i], ot[i]) = st.advance::<DAMPED>(m, vw[i], c[2], dti[i], dec[i]);
    }
}

/// One boundary node (some bonds missing), with an optional extra vertical force `fy_extra`
/// (kN) for a point-force source.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn boundary_node<const DAMPED: bool>(
    st: &Stencil,
    inp: &Inputs,
    out: &mut RowOut,
    p: usize,
    lp: usize,
    off: &[isize; 6],
    fy_extra: f64,
) {
    let mut nx = [0.0; 6];
    let mut ny = [0.0; 6];
    let mut nt = [0.0; 6];
    let mut w = [0.0; 6];
    let mask = inp.mask[p];
    for b in 0..6 {
        let q = (p as isize + off[b]) as usize;
        nx[b] = inp.ux[q];
        ny[b] = inp.uy[q];
        nt[b] = inp.th[q];
        w[b] = ((mask >> b) & 1) as f64;
    }
    let (fx, fy, m) = node_forces(&st.k, inp.ux[p], inp.uy[p], inp.th[p], &nx, &ny, &nt, &w);
    let fy = fy + fy_extra;
    (out.vx[lp], out.ux[lp]) =
        st.advance::<DAMPED>(fx, out.vx[lp], inp.ux[p], inp.dtm[p], inp.decay[p]);
    (out.vy[lp], out.uy[lp]) =
        st.advance::<DAMPED>(fy, out.vy[lp], inp.uy[p], inp.dtm[p], inp.decay[p]);
    (out.w[lp], out.th[lp]) =
        st.advance::<DAMPED>(m, out.w[lp], inp.th[p], inp.dti[p], inp.decay[p]);
}

/// The forces and moment on node `p` from the current displacements (no damping); used by
/// tests and diagnostics, not the time loop.
pub fn forces_at(k: &KernelConsts, inp: &Inputs, p: usize, off: &[isize; 6]) -> (f64, f64, f64) {
    let mut nx = [0.0; 6];
    let mut ny = [0.0; 6];
    let mut nt = [0.0; 6];
    let mut w = [0.0; 6];
    for b in 0..6 {
        let q = (p as isize + off[b]) as usize;
        nx[b] = inp.ux[q];
        ny[b] = inp.uy[q];
        nt[b] = inp.th[q];
        w[b] = ((inp.mask[p] >> b) & 1) as f64;
    }
    node_forces(k, inp.ux[p], inp.uy[p], inp.th[p], &nx, &ny, &nt, &w)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paired interior stencil equals the six-bond sum, on random states, to rounding.
    #[test]
    fn interior_stencil_equals_the_bond_sum() {
        let k = KernelConsts {
            kn: 77890.0,
            ks: 0.2 * 77890.0,
            hd: 0.04,
            dt: 0.01,
            zeta: 0.12,
        };
        let st = Stencil::new(&k);
        let mut seed = 0x9e3779b97f4a7c15u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..1000 {
            let mut v = [[0.0; 3]; 7];
            for n in v.iter_mut() {
                *n = [1e-3 * rnd(), 1e-3 * rnd(), 2e-2 * rnd()];
            }
            let [c, e, ne, nw, w, sw, se] = v;
            let nb = [e, ne, nw, w, sw, se];
            let nx = nb.map(|q| q[0]);
            let ny = nb.map(|q| q[1]);
            let nt = nb.map(|q| q[2]);
            let want = node_forces(&k, c[0], c[1], c[2], &nx, &ny, &nt, &[1.0; 6]);
            let got = st.forces(c, e, ne, nw, w, sw, se);
            // Scale: the largest single bond term, Kn·|u| ~ 1e2.
            let scale = k.kn * 1e-3;
            for (g, w) in [(got.0, want.0), (got.1, want.1), (got.2, want.2)] {
                assert!((g - w).abs() <= 1e-13 * scale, "{g} vs {w}");
            }
        }
    }

    fn sgn(x: f64) -> f64 {
        ((x > 0.0) as u8 as f64) - ((x < 0.0) as u8 as f64)
    }

    /// The three-way damping factor gives the same bits as `1 − ζ sgn(G) sgn(p)`.
    #[test]
    fn damping_factor_matches_the_product_of_signs() {
        let k = KernelConsts {
            kn: 1.0,
            ks: 0.3,
            hd: 0.5,
            dt: 0.05,
            zeta: 0.12,
        };
        let st = Stencil::new(&k);
        let vals = [-2.0, -1e-300, -0.0, 0.0, 1e-300, 3.0];
        for &g in &vals {
            for &v in &vals {
                for dtm in [0.0, 0.05] {
                    let want = g * (1.0 - k.zeta * sgn(g) * sgn((0.5 * g).mul_add(dtm, v)));
                    assert_eq!(st.damp(g, v, dtm).to_bits(), want.to_bits(), "{g} {v}");
                }
            }
        }
    }
}
