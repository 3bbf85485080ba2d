//! Verification of the time stepping against outside truth: rigid-body invariance, exact
//! Bloch modes, the leapfrog energy invariant, the stability limit and damping identities.

use super::*;
use crate::bloch::LatticeParams;
use crate::lattice::Domain;

/// Table 2 inputs (docs/physics.md units).
const D: f64 = 0.08;
const M: f64 = 49.72;
const I: f64 = 0.04;
const KN: f64 = 77_890.0;
const KS: f64 = 15_580.0;

fn params() -> LatticeParams {
    LatticeParams {
        d: D,
        mass: M,
        inertia: I,
        kn: KN,
        ks: KS,
    }
}

fn spec(domain: Domain, edge: EdgeCondition, dt: f64, zeta: f64) -> ModelSpec {
    let lattice = Lattice::new(D, domain);
    let n = lattice.exists.len();
    ModelSpec {
        lattice: lattice.into(),
        kn: KN,
        ks: KS,
        mass: PerNode::Values(vec![M; n]),
        inertia: PerNode::Values(vec![I; n]),
        edge,
        zeta,
        dt,
        source: None,
        omega_max: f64::NAN,
    }
}

/// A small deterministic generator (splitmix64) for reproducible random fields.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

#[test]
fn rigid_translation_and_rotation_give_no_force() {
    let mut sim = Simulation::new(spec(
        Domain::HalfDisc { radius: 2.0 },
        EdgeCondition::Free,
        0.01,
        0.0,
    ));
    let (a, b, phi) = (1e-3, -2e-3, 3e-4);
    sim.set_state(|x, y| ([a - phi * y, b + phi * x, phi], [0.0; 3]));
    // Each bond strain is a difference of O(|u|) terms; its rounding error is ~1e-16·|u|.
    let scale = KN * 3e-3 * 1e-13;
    let mut checked = 0;
    for (_, f) in sim.forces() {
        assert!(f[0].abs() < scale && f[1].abs() < scale, "force {f:?}");
        assert!(f[2].abs() < scale * D, "moment {f:?}");
        checked += 1;
    }
    assert!(checked > 500);
}

/// Seed one Bloch mode in a periodic box and measure its frequency from the exact
/// three-term recurrence u_{n+1} + u_{n−1} = 2 cos(ω̃Δt) u_n of a single leapfrog mode.
fn bloch_mode_frequency_error(p: i64, q: i64, branch: usize) -> f64 {
    let (nxc, nyc) = (16usize, 16usize);
    let dt = 0.01;
    let mut sim = Simulation::new(spec(
        Domain::Periodic { nx: nxc, ny: nyc },
        EdgeCondition::Free,
        dt,
        0.0,
    ));
    let h = D * crate::lattice::SQRT3_2;
    let two_pi = 2.0 * std::f64::consts::PI;
    let kx = two_pi * p as f64 / (nxc as f64 * D);
    let ky = two_pi * q as f64 / (nyc as f64 * h);
    let modes = params().modes(kx, ky);
    let omega = modes.omega[branch];
    let wt = 2.0 * (0.5 * dt * omega).asin() / dt; // leapfrog frequency
    let v: Vec<_> = (0..3).map(|r| modes.vectors[(r, branch)]).collect();
    let amp = 1e-3 / v.iter().map(|c| c.norm()).fold(0.0, f64::max);
    sim.set_state(|x, y| {
        let ph = kx * x + ky * y;
        let now = nalgebra::Complex::new(0.0, ph).exp();
        let before = nalgebra::Complex::new(0.0, ph + wt * dt).exp();
        let mut u = [0.0; 3];
        let mut vel = [0.0; 3];
        for r in 0..3 {
            u[r] = amp * (v[r] * now).re;
            vel[r] = amp * ((v[r] * now).re - (v[r] * before).re) / dt;
        }
        (u, vel)
    });
    // Record the component with the largest amplitude at one node.
    let node = sim.lattice.index(5, 7);
    let comp = (0..3)
        .max_by(|&a, &b| v[a].norm().total_cmp(&v[b].norm()))
        .unwrap();
    let read = |s: &Simulation| [s.ux[node], s.uy[node], s.th[node]][comp];
    let mut series = vec![read(&sim)];
    for _ in 0..4000 {
        sim.step();
        series.push(read(&sim));
    }
    let (mut num, mut den) = (0.0, 0.0);
    for n in 1..series.len() - 1 {
        num += series[n] * (series[n + 1] + series[n - 1]);
        den += 2.0 * series[n] * series[n];
    }
    let measured = (num / den).acos() / dt;
    (measured - wt).abs() / wt
}

#[test]
fn single_bloch_modes_oscillate_at_the_leapfrog_frequency() {
    // 0°: k = (2π·3/(16 d), 0); 30°: k = (2π·2/(16 d), 2π·1/(16 h)), since 2q·nx = p·ny.
    for (p, q) in [(3, 0), (2, 1)] {
        for branch in 0..3 {
            let err = bloch_mode_frequency_error(p, q, branch);
            eprintln!("Bloch mode k=({p},{q}) branch {branch}: relative frequency error {err:e}");
            assert!(
                err <= 1e-9,
                "k=({p},{q}) branch {branch}: relative error {err:e}"
            );
        }
    }
}

fn energy_run(edge: EdgeCondition, dt: f64, steps: usize) -> (f64, f64, f64) {
    let mut sim = Simulation::new(spec(
        Domain::Rectangle {
            width: 1.6,
            height: 1.2,
        },
        edge,
        dt,
        0.0,
    ));
    let mut rng = Rng(7);
    sim.set_state(|x, y| {
        let g = (-((x - 0.2).powi(2) + (y + 0.5).powi(2)) / 0.05).exp();
        (
            [1e-3 * g + 1e-5 * rng_free(x, y, 1), -5e-4 * g, 2e-3 * g],
            [0.0, 0.0, 0.0],
        )
    });
    let _ = rng.next();
    let (mut emin, mut emax) = (f64::INFINITY, 0.0f64);
    let mut shadow0 = None;
    let mut shadow_dev = 0.0f64;
    for n in 0..steps {
        if n % 50 == 0 {
            let e = sim.step_with_energy();
            emin = emin.min(e.total);
            emax = emax.max(e.total);
            let s0 = *shadow0.get_or_insert(e.shadow);
            shadow_dev = shadow_dev.max((e.shadow - s0).abs() / s0);
        } else {
            sim.step();
        }
    }
    ((emax - emin) / emax, shadow_dev, emax)
}

/// A deterministic pseudo-random field of position (hash of the coordinates).
fn rng_free(x: f64, y: f64, salt: u64) -> f64 {
    let mut r = Rng((x.to_bits() ^ y.to_bits().rotate_left(17)).wrapping_add(salt));
    r.next()
}

#[test]
fn energy_is_conserved_over_100k_steps() {
    let om = params().omega_max().omega;
    for edge in [EdgeCondition::Free, EdgeCondition::Fixed] {
        for dt in [0.01, 0.005] {
            let (band, shadow_dev, _) = energy_run(edge, dt, 100_000);
            // For each leapfrog mode the synchronised energy oscillates within a relative band
            // of (Ω Δt)²/4 (derived from sin(ω̃Δt/2) = ΩΔt/2); Ω ≤ Ω_max bounds the sum.
            let bound = (om * dt).powi(2) / 4.0;
            eprintln!("{edge:?} dt={dt}: energy band {band:e} (bound {bound:e}), shadow drift {shadow_dev:e}");
            assert!(band <= bound, "{edge:?} dt={dt}: band {band:e} > {bound:e}");
            // The exact leapfrog invariant only accumulates rounding: ~1e-16 per step, random
            // walk over 1e5 steps; 1e-11 leaves a wide margin yet catches any real drift.
            assert!(
                shadow_dev <= 1e-11,
                "{edge:?} dt={dt}: shadow drift {shadow_dev:e}"
            );
        }
    }
}

#[test]
fn stability_limit_is_sharp() {
    let om = params().omega_max().omega;
    let dt_cr = 2.0 / om;
    let grow = |factor: f64, steps: usize| {
        // 8×8 includes the M points, where Ω_max sits.
        let mut sim = Simulation::new(spec(
            Domain::Periodic { nx: 8, ny: 8 },
            EdgeCondition::Free,
            factor * dt_cr,
            0.0,
        ));
        sim.set_state(|x, y| {
            (
                [
                    1e-3 * rng_free(x, y, 1),
                    1e-3 * rng_free(x, y, 2),
                    1e-2 * rng_free(x, y, 3),
                ],
                [0.0; 3],
            )
        });
        let a0 = sim.max_displacement();
        let mut amax = 0.0f64;
        for _ in 0..steps {
            sim.step();
            amax = amax.max(sim.max_displacement());
        }
        amax / a0
    };
    let stable = grow(0.999, 20_000);
    assert!(stable < 50.0, "0.999 Δt_cr grew by {stable}");
    let unstable = grow(1.001, 2_000);
    eprintln!("growth over the run: 0.999 Δt_cr → {stable:.3}, 1.001 Δt_cr → {unstable:e}");
    assert!(unstable > 1e6, "1.001 Δt_cr grew only by {unstable}");
}

fn paper_source(sim_lat: &Lattice) -> Source {
    Source {
        node: sim_lat.nearest_node(0.0, 0.0).unwrap(),
        wavelet: Wavelet::Ricker {
            amplitude: 1e-3,
            frequency: 2.0,
            period: 0.5,
            delay: 0.0,
        },
        mode: SourceMode::Displacement,
    }
}

#[test]
fn full_damping_freezes_everything_but_the_source() {
    let mut sp = spec(
        Domain::HalfDisc { radius: 2.0 },
        EdgeCondition::Free,
        0.01,
        1.0,
    );
    sp.source = Some(paper_source(&sp.lattice));
    let src = sp.source.unwrap().node;
    let mut sim = Simulation::new(sp);
    for _ in 0..300 {
        sim.step();
    }
    assert!(sim.uy[src] != 0.0);
    for &p in &sim.lattice.nodes {
        if p != src {
            assert_eq!(
                (sim.ux[p], sim.uy[p], sim.th[p]),
                (0.0, 0.0, 0.0),
                "node {p} moved"
            );
        }
    }
}

fn run_arrays(zeta: f64, kernel: DampingKernel, threads: usize, simd: Option<&str>) -> Vec<u64> {
    let mut sp = spec(
        Domain::HalfDisc { radius: 2.0 },
        EdgeCondition::Absorbing {
            width: 0.5,
            strength: 5.0,
        },
        0.01,
        zeta,
    );
    sp.source = Some(paper_source(&sp.lattice));
    let mut sim = Simulation::new(sp);
    sim.damping_kernel = kernel;
    if let Some(name) = simd {
        sim.force_simd(name);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..400 {
            sim.step();
        }
    });
    [&sim.ux, &sim.uy, &sim.th, &sim.vx, &sim.vy, &sim.w]
        .iter()
        .flat_map(|a| a.iter().map(|v| v.to_bits()))
        .collect()
}

#[test]
fn zero_damping_equals_undamped_bit_for_bit() {
    let undamped = run_arrays(0.0, DampingKernel::Auto, 1, None);
    let damped_kernel = run_arrays(0.0, DampingKernel::AlwaysDamped, 1, None);
    assert!(undamped == damped_kernel);
    // And damping does change the result.
    assert!(undamped != run_arrays(0.12, DampingKernel::Auto, 1, None));
}

#[test]
fn results_do_not_depend_on_threads_or_simd() {
    let one = run_arrays(0.12, DampingKernel::Auto, 1, None);
    assert!(one == run_arrays(0.12, DampingKernel::Auto, 2, None));
    assert!(one == run_arrays(0.12, DampingKernel::Auto, 3, None));
    // Every instruction-set variant gives the same bits (no fused multiply-adds are used).
    for simd in ["baseline", "avx2", "avx512f"] {
        assert!(
            one == run_arrays(0.12, DampingKernel::Auto, 1, Some(simd)),
            "{simd}"
        );
    }
}

/// The uniform lattice's scalar mass and inertia give the same bits as per-node arrays of the
/// same values (the config layer builds the former, the FEM and tests the latter).
#[test]
fn uniform_mass_and_inertia_equal_per_node_arrays() {
    let per_node = spec(
        Domain::HalfDisc { radius: 2.0 },
        EdgeCondition::Absorbing {
            width: 0.5,
            strength: 5.0,
        },
        0.01,
        0.12,
    );
    let mut uniform = per_node.clone();
    (uniform.mass, uniform.inertia) = (PerNode::Uniform(M), PerNode::Uniform(I));
    let run = |mut sp: ModelSpec| {
        sp.source = Some(paper_source(&sp.lattice));
        let mut sim = Simulation::new(sp);
        for _ in 0..200 {
            sim.step();
        }
        let e = sim.step_with_energy();
        let mut bits: Vec<u64> = [&sim.ux, &sim.uy, &sim.th, &sim.vx, &sim.vy, &sim.w]
            .iter()
            .flat_map(|a| a.iter().map(|v| v.to_bits()))
            .collect();
        bits.extend([e.total.to_bits(), e.shadow.to_bits()]);
        bits
    };
    let (a, b) = (run(per_node), run(uniform));
    assert!(a == b);
    assert!(a.iter().any(|&v| f64::from_bits(v) != 0.0), "nothing moved");
}

/// A point force changes the total momentum by exactly its impulse Σ F(t_n) Δt: the internal
/// bond forces cancel pairwise (each bond is computed from both ends with the same arithmetic,
/// so only rounding remains). Free edges, undamped.
#[test]
fn point_force_impulse_equals_momentum_change() {
    let mut sp = spec(
        Domain::HalfDisc { radius: 2.0 },
        EdgeCondition::Free,
        0.01,
        0.0,
    );
    let node = sp.lattice.nearest_node(0.0, 0.0).unwrap();
    // A quarter cosine cycle (f = 1 MHz over T/2 = 0.25 µs): a net impulse of −A0/(2π f).
    let wavelet = Wavelet::Cosine {
        amplitude: 5.0,
        frequency: 1.0,
        period: 0.5,
        delay: 0.1,
    };
    sp.source = Some(Source {
        node,
        wavelet,
        mode: SourceMode::Force,
    });
    let mut sim = Simulation::new(sp);
    let mut impulse = 0.0;
    for n in 0..300 {
        impulse += wavelet.value(n as f64 * 0.01).unwrap_or(0.0) * 0.01;
        sim.step();
    }
    let (mut px, mut py) = (0.0, 0.0);
    for &p in &sim.lattice.nodes {
        px += M * sim.vx[p];
        py += M * sim.vy[p];
    }
    // Rounding: ~1e-16 relative per force term, O(nodes · steps) terms of size ≤ |F|.
    let tol = 1e-9 * impulse.abs().max(1.0);
    assert!(
        (py - impulse).abs() < tol,
        "p_y = {py}, impulse = {impulse}"
    );
    assert!(px.abs() < tol, "p_x = {px}");
    assert!(
        (impulse + 5.0 / (2.0 * std::f64::consts::PI)).abs() < 0.05,
        "impulse {impulse}"
    );
}
