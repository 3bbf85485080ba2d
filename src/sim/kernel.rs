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

#[inline(always)]
fn sgn(x: f64) -> f64 {
    ((x > 0.0) as u8 as f64) - ((x < 0.0) as u8 as f64)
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

/// Damping and leapfrog update of one degree of freedom; returns (v', u').
#[inline(always)]
fn advance<const DAMPED: bool>(
    k: &KernelConsts,
    g: f64,
    v: f64,
    u: f64,
    dtm: f64,
    decay: f64,
) -> (f64, f64) {
    let g = if DAMPED {
        g * (1.0 - k.zeta * sgn(g) * sgn(v + 0.5 * g * dtm))
    } else {
        g
    };
    let v = (v + g * dtm) * decay;
    (v, u + v * k.dt)
}

/// A contiguous run of nodes in one row with all six bonds present.
///
/// `a` is the global padded index of the first node, `la` its index in the row-local output
/// slices, `n` the run length, `off` the neighbour offsets for this row's shift.
#[inline(always)]
pub fn interior_run<'a, const DAMPED: bool>(
    k: &KernelConsts,
    inp: &Inputs<'a>,
    out: &mut RowOut,
    a: usize,
    la: usize,
    n: usize,
    off: &[isize; 6],
) {
    // Slices of equal length n let the compiler drop bounds checks and vectorise.
    let nb = |s: &'a [f64], o: isize| -> &'a [f64] { &s[(a as isize + o) as usize..][..n] };
    let cx = &inp.ux[a..][..n];
    let cy = &inp.uy[a..][..n];
    let ct = &inp.th[a..][..n];
    let (x0, x1, x2) = (nb(inp.ux, off[0]), nb(inp.ux, off[1]), nb(inp.ux, off[2]));
    let (x3, x4, x5) = (nb(inp.ux, off[3]), nb(inp.ux, off[4]), nb(inp.ux, off[5]));
    let (y0, y1, y2) = (nb(inp.uy, off[0]), nb(inp.uy, off[1]), nb(inp.uy, off[2]));
    let (y3, y4, y5) = (nb(inp.uy, off[3]), nb(inp.uy, off[4]), nb(inp.uy, off[5]));
    let (t0, t1, t2) = (nb(inp.th, off[0]), nb(inp.th, off[1]), nb(inp.th, off[2]));
    let (t3, t4, t5) = (nb(inp.th, off[3]), nb(inp.th, off[4]), nb(inp.th, off[5]));
    let dtm = &inp.dtm[a..][..n];
    let dti = &inp.dti[a..][..n];
    let dec = &inp.decay[a..][..n];
    interior_kernel::<DAMPED>(
        k,
        [cx, cy, ct],
        [x0, x1, x2, x3, x4, x5],
        [y0, y1, y2, y3, y4, y5],
        [t0, t1, t2, t3, t4, t5],
        [dtm, dti, dec],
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
    k: &KernelConsts,
    c: [&[f64]; 3],
    x: [&[f64]; 6],
    y: [&[f64]; 6],
    t: [&[f64]; 6],
    coef: [&[f64]; 3],
    vx: &mut [f64],
    vy: &mut [f64],
    vw: &mut [f64],
    ox: &mut [f64],
    oy: &mut [f64],
    ot: &mut [f64],
) {
    let n = vx.len();
    let (cx, cy, ct) = (&c[0][..n], &c[1][..n], &c[2][..n]);
    let (x0, x1, x2, x3, x4, x5) = (
        &x[0][..n],
        &x[1][..n],
        &x[2][..n],
        &x[3][..n],
        &x[4][..n],
        &x[5][..n],
    );
    let (y0, y1, y2, y3, y4, y5) = (
        &y[0][..n],
        &y[1][..n],
        &y[2][..n],
        &y[3][..n],
        &y[4][..n],
        &y[5][..n],
    );
    let (t0, t1, t2, t3, t4, t5) = (
        &t[0][..n],
        &t[1][..n],
        &t[2][..n],
        &t[3][..n],
        &t[4][..n],
        &t[5][..n],
    );
    let (dtm, dti, dec) = (&coef[0][..n], &coef[1][..n], &coef[2][..n]);
    let (vy, vw, ox, oy, ot) = (
        &mut vy[..n],
        &mut vw[..n],
        &mut ox[..n],
        &mut oy[..n],
        &mut ot[..n],
    );
    const ONES: [f64; 6] = [1.0; 6];
    for i in 0..n {
        let (fx, fy, m) = node_forces(
            k,
            cx[i],
            cy[i],
            ct[i],
            &[x0[i], x1[i], x2[i], x3[i], x4[i], x5[i]],
            &[y0[i], y1[i], y2[i], y3[i], y4[i], y5[i]],
            &[t0[i], t1[i], t2[i], t3[i], t4[i], t5[i]],
            &ONES,
        );
        (vx[i], ox[i]) = advance::<DAMPED>(k, fx, vx[i], cx[i], dtm[i], dec[i]);
        (vy[i], oy[i]) = advance::<DAMPED>(k, fy, vy[i], cy[i], dtm[i], dec[i]);
        (vw[i], ot[i]) = advance::<DAMPED>(k, m, vw[i], ct[i], dti[i], dec[i]);
    }
}

/// One boundary node (some bonds missing), with an optional extra vertical force `fy_extra`
/// (kN) for a point-force source.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn boundary_node<const DAMPED: bool>(
    k: &KernelConsts,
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
    let (fx, fy, m) = node_forces(k, inp.ux[p], inp.uy[p], inp.th[p], &nx, &ny, &nt, &w);
    let fy = fy + fy_extra;
    (out.vx[lp], out.ux[lp]) =
        advance::<DAMPED>(k, fx, out.vx[lp], inp.ux[p], inp.dtm[p], inp.decay[p]);
    (out.vy[lp], out.uy[lp]) =
        advance::<DAMPED>(k, fy, out.vy[lp], inp.uy[p], inp.dtm[p], inp.decay[p]);
    (out.w[lp], out.th[lp]) =
        advance::<DAMPED>(k, m, out.w[lp], inp.th[p], inp.dti[p], inp.decay[p]);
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
