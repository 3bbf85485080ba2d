//! Verification of the FEM against outside truth: patch tests (exact linear fields, the
//! divergence theorem on the boundary), the continuum long-wave speeds, the central-spring
//! equivalence at Ks = 0, the element eigenvalue bound against a dense eigen-solve, the
//! leapfrog energy invariant, O(h²) convergence to an exact standing wave, and thread-count
//! invariance.

use super::*;
use crate::bloch::LatticeParams;
use crate::lattice::{Domain, EdgeCondition, Lattice, DIRECTIONS, FULL_MASK, SQRT3_2};
use crate::sim::{Source, SourceMode, Wavelet};

/// Table 2 inputs (docs/physics.md units).
const D: f64 = 0.08;
const M: f64 = 49.72;
const KN: f64 = 77_890.0;
const KS: f64 = 15_580.0;

fn params(ks: f64) -> LatticeParams {
    LatticeParams {
        d: D,
        mass: M,
        inertia: 0.04,
        kn: KN,
        ks,
    }
}

fn model(domain: Domain, ks: f64) -> FemModel {
    FemModel::new(Lattice::new(D, domain), &params(ks), Continuum::Relaxed).unwrap()
}

fn half_disc(radius: f64) -> Domain {
    Domain::HalfDisc { radius }
}

/// A deterministic pseudo-random number in [−½, ½) from a seed (splitmix64).
fn hash(seed: u64) -> f64 {
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

fn field(x: f64, y: f64, salt: u64) -> f64 {
    hash(x.to_bits() ^ y.to_bits().rotate_left(17) ^ salt.rotate_left(40))
}

#[test]
fn masses_are_m_inside_and_area_thirds_on_the_boundary() {
    let fm = model(half_disc(1.0), KS);
    let lat = fm.lattice();
    let tris = lat.triangles();
    assert_eq!(fm.element_count(), tris.len());
    // Total lumped mass = ρ_cell × mesh area = (m / (√3 d²/2)) × n_tri √3 d²/4 = n_tri m/2.
    let total: f64 = lat.nodes.iter().map(|&p| fm.nodal_mass(p)).sum();
    let expect = tris.len() as f64 * M / 2.0;
    assert!(
        (total - expect).abs() <= 1e-12 * expect,
        "{total} vs {expect}"
    );
    let mut interior = 0;
    for &p in &lat.nodes {
        if lat.is_interior(p) {
            // All six triangles exist around a node with all six bonds.
            assert_eq!(fm.nodal_mass(p), M);
            interior += 1;
        } else {
            assert!(fm.nodal_mass(p) < M);
        }
    }
    assert!(interior > 200);
}

#[test]
fn linear_field_patch_test() {
    let fm = model(half_disc(1.0), KS);
    let (lambda, mu) = fm.lame();
    let g = [[1.0e-3, 2.0e-4], [-5.0e-4, 3.0e-4]];
    let u0 = [1e-4, -2e-4];
    let lat = fm.lattice().clone();
    let mut sim = FemSimulation::new(fm, EdgeCondition::Free, 0.0, 0.001, None).unwrap();
    sim.set_state(|x, y| {
        (
            [
                u0[0] + g[0][0] * x + g[0][1] * y,
                u0[1] + g[1][0] * x + g[1][1] * y,
            ],
            [0.0; 2],
        )
    });
    let (exx, eyy, exy) = (g[0][0], g[1][1], 0.5 * (g[0][1] + g[1][0]));
    let sigma = [
        lambda * (exx + eyy) + 2.0 * mu * exx,
        lambda * (exx + eyy) + 2.0 * mu * eyy,
        2.0 * mu * exy,
    ];
    // Rounding: each difference u_q − u_p carries ~1e-16·|u| ≈ 1e-19 mm, times stencil entries
    // ~Kn, 12 terms; the boundary forces are σ·d ≈ Kn |G| d. 1e-12 of the latter is ~100× the
    // rounding and far below any assembly error.
    let f_scale = KN * 1e-3 * D;
    let forces = sim.forces();
    let mut boundary_checked = 0;
    for (k, &p) in lat.nodes.iter().enumerate() {
        let f = forces[k];
        // Expected: −σ·(Σ over the node's boundary edges of ½ L n_out), from ∫∇N_i dA = ∮N_i n ds.
        let w = sim.model().wedges[p];
        let mut nsum = [0.0, 0.0];
        for b in 0..6 {
            let (left, right) = (w & (1 << b) != 0, w & (1 << ((b + 5) % 6)) != 0);
            let (nx, ny) = DIRECTIONS[b];
            // A triangle only on the left of the edge direction: outward normal on the right.
            let n_out = match (left, right) {
                (true, false) => [ny, -nx],
                (false, true) => [-ny, nx],
                _ => [0.0, 0.0],
            };
            nsum[0] += 0.5 * D * n_out[0];
            nsum[1] += 0.5 * D * n_out[1];
        }
        let expect = [
            -(sigma[0] * nsum[0] + sigma[2] * nsum[1]),
            -(sigma[2] * nsum[0] + sigma[1] * nsum[1]),
        ];
        if w == FULL_MASK {
            assert!(expect[0] == 0.0 && expect[1] == 0.0);
        } else {
            boundary_checked += 1;
        }
        for c in 0..2 {
            assert!(
                (f[c] - expect[c]).abs() <= 1e-12 * f_scale,
                "node {p} (wedges {w:06b}): force {f:?}, expected {expect:?}"
            );
        }
        // The exact constant stress at every node.
        let s = sim.stress_at(p).unwrap();
        let s_scale = sigma.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for c in 0..3 {
            assert!(
                (s[c] - sigma[c]).abs() <= 1e-12 * s_scale,
                "node {p}: stress {s:?} vs {sigma:?}"
            );
        }
        assert!((sim.rotation_at(p) - 0.5 * (g[1][0] - g[0][1])).abs() <= 1e-15);
    }
    assert!(boundary_checked > 50);
}

#[test]
fn rigid_motion_gives_no_force_anywhere() {
    let fm = model(half_disc(1.0), KS);
    let mut sim = FemSimulation::new(fm, EdgeCondition::Free, 0.0, 0.001, None).unwrap();
    let (a, b, phi) = (1e-3, -2e-3, 3e-4);
    sim.set_state(|x, y| ([a - phi * y, b + phi * x], [0.0; 2]));
    // Same rounding argument as the patch test, with |u| ≈ 3e-3 mm.
    let scale = KN * 3e-3 * 1e-13;
    for f in sim.forces() {
        assert!(f[0].abs() < scale && f[1].abs() < scale, "force {f:?}");
    }
    let lat = sim.lattice().clone();
    for &p in &lat.nodes {
        assert!((sim.rotation_at(p) - phi).abs() <= 1e-15 + 1e-12 * phi);
        let s = sim.stress_at(p).unwrap();
        assert!(s.iter().all(|v| v.abs() < 1e-12 * KN * phi), "{s:?}");
    }
}

#[test]
fn long_wave_speeds_are_the_continuum_and_lsm_relaxed_speeds() {
    let p = params(KS);
    let fm = model(Domain::Periodic { nx: 6, ny: 6 }, KS);
    let (lambda, mu) = fm.lame();
    let rho = M / (3f64.sqrt() * 0.5 * D * D);
    let cp = ((lambda + 2.0 * mu) / rho).sqrt();
    let cs = (mu / rho).sqrt();
    // Cross-check the formulas of docs/physics.md: c_P² = 3(3Kn+Ks)d²/(8m), c_S² = 3(Kn+Ks)d²/(8m).
    assert!((cp * cp - 3.0 * (3.0 * KN + KS) * D * D / (8.0 * M)).abs() < 1e-12 * cp * cp);
    assert!((cs * cs - 3.0 * (KN + KS) * D * D / (8.0 * M)).abs() < 1e-12 * cs * cs);
    for i in 0..12 {
        let angle = i as f64 * std::f64::consts::PI / 12.0 + 0.01;
        let (fp, fs) = fm.long_wave_speeds(angle);
        // At k d = 1e-6 the dispersive correction is O((kd)²) ≈ 1e-12; sin² keeps the entries
        // at full relative precision, so 1e-8 is met with a wide margin.
        assert!(
            (fp - cp).abs() <= 1e-8 * cp,
            "angle {angle}: c_P {fp} vs {cp}"
        );
        assert!(
            (fs - cs).abs() <= 1e-8 * cs,
            "angle {angle}: c_S {fs} vs {cs}"
        );
        let lsm = p.long_wave(angle);
        assert!((fp - lsm.c_p).abs() <= 1e-8 * cp, "{fp} vs LSM {}", lsm.c_p);
        assert!(
            (fs - lsm.c_s_relaxed).abs() <= 1e-8 * cs,
            "{fs} vs LSM relaxed {}",
            lsm.c_s_relaxed
        );
    }
    // And the dispersion is O((kd)²): at k d = 0.02 the P and S phase speeds are lower than
    // the continuum's by less than (kd)²/8 (lumped-mass P1 is dispersion-soft).
    let k = 0.02 / D;
    let [lo, hi] = fm.bloch_frequencies(k, 0.0);
    let (dp, ds) = (1.0 - hi / (k * cp), 1.0 - lo / (k * cs));
    assert!(dp > 0.0 && dp < 0.02f64.powi(2) / 8.0, "P dispersion {dp}");
    assert!(ds > 0.0 && ds < 0.02f64.powi(2) / 8.0, "S dispersion {ds}");
}

#[test]
fn frozen_rotation_long_wave_speeds_are_the_lsm_frozen_speeds() {
    // The rotation modulus η = √3 Ks/2 (Cauchy–Born with θ = 0) must reproduce the frozen
    // lattice's Bloch long waves, c_S² = 3(Kn + 3Ks)d²/(8m), and leave c_P alone.
    let p = params(KS);
    let fm = FemModel::new(
        Lattice::new(D, Domain::Periodic { nx: 6, ny: 6 }),
        &p,
        Continuum::FrozenRotation,
    )
    .unwrap();
    let (cp, cs) = fm.continuum_speeds();
    assert!((cs * cs - 3.0 * (KN + 3.0 * KS) * D * D / (8.0 * M)).abs() < 1e-12 * cs * cs);
    for i in 0..12 {
        let angle = i as f64 * std::f64::consts::PI / 12.0 + 0.01;
        let (fp, fs) = fm.long_wave_speeds(angle);
        let lsm = p.long_wave(angle);
        assert!((fp - lsm.c_p).abs() <= 1e-8 * cp, "{fp} vs LSM {}", lsm.c_p);
        assert!(
            (fs - lsm.c_s_frozen).abs() <= 1e-8 * cs,
            "angle {angle}: {fs} vs LSM frozen {}",
            lsm.c_s_frozen
        );
        assert!((fp - cp).abs() <= 1e-8 * cp && (fs - cs).abs() <= 1e-8 * cs);
    }
    // The material: Eqs. 66–67 plus η.
    let mat = fm.material();
    assert_eq!((mat.lambda, mat.mu), lame(KN, KS));
    assert!((mat.eta - 0.5 * 3f64.sqrt() * KS).abs() < 1e-9);
    assert_eq!(
        model(Domain::Periodic { nx: 6, ny: 6 }, KS).material().eta,
        0.0
    );
}

#[test]
fn with_ks_zero_the_interior_stencil_is_the_central_spring_lattice() {
    let fm = model(half_disc(1.0), 0.0);
    let lat = fm.lattice().clone();
    let lsm = params(0.0);
    // Interior: B_b = −Kn n_b n_bᵀ, the central spring; Bloch matrices equal the LSM's H_uu.
    let src = lat.nearest_node(0.0, -8.0 * D * SQRT3_2).unwrap();
    assert!(lat.is_interior(src));
    let st = fm.stencil(src).unwrap();
    for (b, &(nx, ny)) in DIRECTIONS.iter().enumerate() {
        let spring = [
            [-KN * nx * nx, -KN * nx * ny],
            [-KN * ny * nx, -KN * ny * ny],
        ];
        for r in 0..2 {
            for c in 0..2 {
                // Entries are sums of a few O(Kn) products: rounding ~1e-16 Kn.
                assert!(
                    (st[b][r][c] - spring[r][c]).abs() <= 1e-12 * KN,
                    "dir {b}: {:?} vs {spring:?}",
                    st[b]
                );
            }
        }
    }
    for i in 0..20 {
        let (kx, ky) = (40.0 * hash(i), 40.0 * hash(100 + i));
        let h = fm.bloch_matrix(kx, ky);
        let l = lsm.dynamical_matrix(kx, ky);
        for r in 0..2 {
            for c in 0..2 {
                assert!(
                    (h[(r, c)] - l[(r, c)]).norm() <= 1e-12 * KN,
                    "k = ({kx}, {ky}): {h} vs {l}"
                );
            }
        }
    }
    // On the free surface a bond belongs to one triangle: half the spring, −(Kn/2) n nᵀ.
    let top = lat.nearest_node(0.0, 0.0).unwrap();
    let st = fm.stencil(top).unwrap();
    for b in [0, 3] {
        assert!((st[b][0][0] + 0.5 * KN).abs() <= 1e-12 * KN, "{:?}", st[b]);
        assert!(st[b][0][1].abs() <= 1e-12 * KN && st[b][1][1].abs() <= 1e-12 * KN);
    }
}

#[test]
fn stability_bound_holds_and_unstable_steps_are_refused() {
    // Closed form: λ_max(K_e) = √3 max(λ + µ, µ), so Ω_bound² = 9 Kn/m (Ks ≤ Kn) or
    // 4.5 (Kn + Ks)/m (Ks > Kn). Computed by a 6×6 eigen-solve: rounding ~1e-15.
    // The frozen-rotation material has no closed form here; its bound is checked against the
    // same dense solve.
    let relaxed = Continuum::Relaxed;
    for (ks, continuum, expect) in [
        (KS, relaxed, Some((9.0 * KN / M).sqrt())),
        (0.0, relaxed, Some((9.0 * KN / M).sqrt())),
        (1.5 * KN, relaxed, Some((4.5 * 2.5 * KN / M).sqrt())),
        (KS, Continuum::FrozenRotation, None),
    ] {
        let fm = FemModel::new(Lattice::new(D, half_disc(0.5)), &params(ks), continuum).unwrap();
        if let Some(expect) = expect {
            assert!((fm.omega_max_bound() - expect).abs() <= 1e-12 * expect);
        }
        // Dense eigen-solve of M^{-1/2} K M^{-1/2} on this small free mesh: the true Ω_max.
        let lat = fm.lattice().clone();
        let n = lat.nodes.len();
        let mut a = nalgebra::DMatrix::<f64>::zeros(2 * n, 2 * n);
        let (mut ux, mut uy) = (vec![0.0; lat.exists.len()], vec![0.0; lat.exists.len()]);
        for j in 0..2 * n {
            ux.iter_mut().for_each(|v| *v = 0.0);
            uy.iter_mut().for_each(|v| *v = 0.0);
            let pj = lat.nodes[j / 2];
            let s = 1.0 / fm.nodal_mass(pj).sqrt();
            if j % 2 == 0 {
                ux[pj] = s
            } else {
                uy[pj] = s
            };
            for (i, &p) in lat.nodes.iter().enumerate() {
                let (fx, fy) = fm.force_at(&ux, &uy, p, fm.offsets_of(p));
                let si = 1.0 / fm.nodal_mass(p).sqrt();
                a[(2 * i, j)] = -fx * si;
                a[(2 * i + 1, j)] = -fy * si;
            }
        }
        let asym = (&a - a.transpose()).amax();
        assert!(asym <= 1e-12 * a.amax(), "K is not symmetric: {asym}");
        let exact = nalgebra::SymmetricEigen::new(a).eigenvalues.max().sqrt();
        let power = fm.omega_max_power(20_000);
        let interior = (0..=60)
            .flat_map(|i| (0..=60).map(move |j| (i, j)))
            .map(|(i, j)| {
                let (kx, ky) = (
                    i as f64 / 60.0 * 2.0 * std::f64::consts::PI / D,
                    j as f64 / 60.0 * 4.0 * std::f64::consts::PI / (3f64.sqrt() * D),
                );
                fm.bloch_frequencies(kx, ky)[1]
            })
            .fold(0.0, f64::max);
        eprintln!(
            "ks = {ks}, {continuum:?}: Ω bound {:.4}, dense Ω_max {exact:.4}, power {power:.4}, interior Bloch max ≈ {interior:.4} rad/µs",
            fm.omega_max_bound()
        );
        assert!(exact <= fm.omega_max_bound() * (1.0 + 1e-12));
        assert!(power <= exact * (1.0 + 1e-10) && power >= 0.98 * exact);
        assert!(interior <= fm.omega_max_bound() * (1.0 + 1e-12));
    }
    let fm = model(half_disc(0.5), KS);
    let dt_cr = fm.dt_critical();
    let err = FemSimulation::new(fm.clone(), EdgeCondition::Free, 0.0, 1.001 * dt_cr, None)
        .err()
        .unwrap();
    assert!(matches!(err, FemError::Unstable { .. }));
    let msg = err.to_string();
    assert!(msg.contains(&format!("{}", 1.001 * dt_cr)) && msg.contains(&format!("{dt_cr}")));
    assert!(FemSimulation::new(fm.clone(), EdgeCondition::Free, 0.0, dt_cr, None).is_ok());
    // Bad inputs are typed errors, not panics.
    for bad in [f64::NAN, -1.0, 0.0] {
        let e = FemModel::new(
            Lattice::new(D, half_disc(0.5)),
            &LatticeParams {
                mass: bad,
                ..params(KS)
            },
            Continuum::Relaxed,
        );
        assert!(matches!(
            e,
            Err(FemError::InvalidParameter { name: "mass", .. })
        ));
        assert!(
            FemSimulation::new(fm.clone(), EdgeCondition::Free, bad, 0.001, None).is_err()
                || bad == 0.0
        );
    }
    let src = Source {
        node: usize::MAX,
        wavelet: Wavelet::Ricker {
            amplitude: 1e-3,
            frequency: 2.0,
            period: 0.5,
            delay: 0.0,
        },
        mode: SourceMode::Displacement,
    };
    assert!(matches!(
        FemSimulation::new(fm, EdgeCondition::Free, 0.0, 0.001, Some(src)),
        Err(FemError::DetachedNode { .. })
    ));
}

/// Energies of an undamped, unforced run from a smooth bump plus a little noise.
fn energy_run(edge: EdgeCondition, dt: f64, steps: usize) -> (f64, f64) {
    let fm = model(
        Domain::Rectangle {
            width: 1.6,
            height: 1.2,
        },
        KS,
    );
    let mut sim = FemSimulation::new(fm, edge, 0.0, dt, None).unwrap();
    sim.set_state(|x, y| {
        let g = (-((x - 0.2).powi(2) + (y + 0.5).powi(2)) / 0.05).exp();
        (
            [1e-3 * g + 1e-5 * field(x, y, 1), -5e-4 * g],
            [1e-3 * field(x, y, 2), 0.0],
        )
    });
    let mut shadow0 = None;
    let (mut dev, mut emin, mut emax) = (0.0f64, f64::INFINITY, 0.0f64);
    for n in 0..steps {
        if n % 50 == 0 {
            let e = sim.step_with_energy();
            let s0 = *shadow0.get_or_insert(e.shadow);
            dev = dev.max((e.shadow - s0).abs() / s0);
            emin = emin.min(e.total);
            emax = emax.max(e.total);
        } else {
            sim.step();
        }
    }
    (dev, (emax - emin) / emax)
}

#[test]
fn leapfrog_invariant_is_conserved_over_100k_steps() {
    let om = fem_omega_max_bound(&params(KS), Continuum::Relaxed);
    for edge in [EdgeCondition::Free, EdgeCondition::Fixed] {
        let dt = 0.01;
        let (dev, band) = energy_run(edge, dt, 100_000);
        // Per mode the synchronised energy oscillates within (ΩΔt)²/4 (from
        // sin(ω̃Δt/2) = ΩΔt/2), and Ω ≤ Ω_bound.
        let bound = (om * dt).powi(2) / 4.0;
        eprintln!("{edge:?}: shadow drift {dev:e}, energy band {band:e} (bound {bound:e})");
        assert!(band <= bound && band > 0.0);
        // The invariant only accumulates rounding, ~1e-16 per step as a random walk
        // (≈ 3e-14 after 1e5 steps); 1e-12 is the brief's level and still catches any real
        // drift (an asymmetric K or a mis-timed velocity shows up at 1e-6 or worse).
        assert!(dev <= 1e-12, "{edge:?}: shadow drift {dev:e}");
    }
}

#[test]
fn standing_wave_converges_at_second_order() {
    for (continuum, mode) in [
        (Continuum::Relaxed, WaveMode::P),
        (Continuum::Relaxed, WaveMode::S),
        (Continuum::FrozenRotation, WaveMode::S),
    ] {
        let rows =
            standing_wave_convergence(&params(KS), continuum, mode, &[8, 16, 32, 64]).unwrap();
        for r in &rows {
            eprintln!(
                "{continuum:?} {mode:?}: n = {:3}, h = {:.5} mm, Δt = {:.6} µs, steps {:4}, error {:.4e}, rate {:?}",
                r.columns, r.h, r.dt, r.steps, r.error, r.rate
            );
        }
        // The error is C h² + O(h⁴); from 16 columns on the O(h⁴) share is below a few
        // percent, so the observed order must be 2 ± 0.2.
        for r in &rows[1..] {
            let rate = r.rate.unwrap();
            assert!(
                (rate - 2.0).abs() <= 0.2,
                "{mode:?}: rate {rate} at n = {}",
                r.columns
            );
        }
        // And it is a real error that shrinks: under 1 % at 64 columns.
        assert!(rows[3].error < 1e-2 && rows[0].error > rows[3].error);
    }
    assert!(matches!(
        standing_wave_convergence(&params(KS), Continuum::Relaxed, WaveMode::P, &[8, 7]),
        Err(FemError::InvalidStudy { .. })
    ));
    assert!(standing_wave_convergence(&params(KS), Continuum::Relaxed, WaveMode::P, &[]).is_err());
}

#[test]
fn a_bloch_mode_oscillates_at_the_leapfrog_frequency_of_the_fem_stencil() {
    // The time stepper applies exactly the stencil of the Bloch analysis: a single mode in a
    // periodic box obeys u_{n+1} + u_{n−1} = 2 cos(ω̃Δt) u_n with sin(ω̃Δt/2) = Ω(k)Δt/2.
    let (nxc, nyc) = (16usize, 16usize);
    let fm = model(Domain::Periodic { nx: nxc, ny: nyc }, KS);
    let dt = 0.01;
    let two_pi = 2.0 * std::f64::consts::PI;
    let (kx, ky) = (
        two_pi * 2.0 / (nxc as f64 * D),
        two_pi * 1.0 / (nyc as f64 * D * SQRT3_2),
    );
    let h = fm.bloch_matrix(kx, ky);
    let [_, hi] = fm.bloch_frequencies(kx, ky);
    // Eigenvector of the upper branch: (H − λ)v = 0 → v = (h01, λ − h00).
    let lam = hi * hi * M;
    let v = [h[(0, 1)], nalgebra::Complex::new(lam - h[(0, 0)].re, 0.0)];
    let scale = 1e-3 / v[0].norm().max(v[1].norm());
    let wt = 2.0 * (0.5 * dt * hi).asin() / dt;
    let mut sim = FemSimulation::new(fm, EdgeCondition::Free, 0.0, dt, None).unwrap();
    sim.set_state(|x, y| {
        let now = nalgebra::Complex::new(0.0, kx * x + ky * y).exp();
        let before = nalgebra::Complex::new(0.0, kx * x + ky * y + wt * dt).exp();
        let u = [scale * (v[0] * now).re, scale * (v[1] * now).re];
        let ub = [scale * (v[0] * before).re, scale * (v[1] * before).re];
        (u, [(u[0] - ub[0]) / dt, (u[1] - ub[1]) / dt])
    });
    let node = sim.lattice().index(5, 7);
    let mut series = vec![sim.ux[node]];
    for _ in 0..3000 {
        sim.step();
        series.push(sim.ux[node]);
    }
    let (mut num, mut den) = (0.0, 0.0);
    for n in 1..series.len() - 1 {
        num += series[n] * (series[n + 1] + series[n - 1]);
        den += 2.0 * series[n] * series[n];
    }
    let measured = (num / den).acos() / dt;
    let rel = (measured - wt).abs() / wt;
    // Rounding of a 3000-step recurrence; acos near cos ≈ 1 amplifies by 1/(ω̃Δt)² ≈ 10².
    assert!(rel <= 1e-9, "measured {measured} vs leapfrog {wt}: {rel:e}");
}

fn run_bits(threads: usize) -> Vec<u64> {
    let fm = model(half_disc(2.0), KS);
    let src = Source {
        node: fm.lattice().nearest_node(0.0, 0.0).unwrap(),
        wavelet: Wavelet::Ricker {
            amplitude: 1e-3,
            frequency: 2.0,
            period: 0.5,
            delay: 0.0,
        },
        mode: SourceMode::Displacement,
    };
    let edge = EdgeCondition::Absorbing {
        width: 0.5,
        strength: 5.0,
    };
    let mut sim = FemSimulation::new(fm, edge, 0.12, 0.01, Some(src)).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..400 {
            sim.step();
        }
    });
    [&sim.ux, &sim.uy, &sim.vx, &sim.vy]
        .iter()
        .flat_map(|a| a.iter().map(|v| v.to_bits()))
        .collect()
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let one = run_bits(1);
    assert!(one.iter().any(|&b| b != 0));
    assert!(one == run_bits(2));
    assert!(one == run_bits(3));
}

#[test]
fn full_damping_freezes_everything_but_the_source() {
    let fm = model(half_disc(1.0), KS);
    let node = fm.lattice().nearest_node(0.0, 0.0).unwrap();
    let src = Source {
        node,
        wavelet: Wavelet::Ricker {
            amplitude: 1e-3,
            frequency: 2.0,
            period: 0.5,
            delay: 0.0,
        },
        mode: SourceMode::Displacement,
    };
    let mut sim = FemSimulation::new(fm, EdgeCondition::Free, 1.0, 0.01, Some(src)).unwrap();
    for _ in 0..300 {
        sim.step();
    }
    // ζ = 1: G(1 − sgn(G) sgn(v + GΔt/2M)) = 0 from rest, so no free node ever moves.
    let lat = sim.lattice().clone();
    for &p in &lat.nodes {
        if p != node {
            assert_eq!((sim.ux[p], sim.uy[p]), (0.0, 0.0), "node {p} moved");
        }
    }
    assert!(sim.uy[node] != 0.0);
}
