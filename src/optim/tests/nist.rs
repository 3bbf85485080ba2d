//! NIST StRD nonlinear regression: all 27 problems, both starting points,
//! parsed from the certified files in `tests/data/nist-strd/`.
//!
//! A case is solved when every parameter agrees with its certified value to
//! LRE ≥ 4 (LRE = −log10(|x − c|/|c|), capped at 15), the criterion of
//! McCullough (1999) used for NL2SOL, MINPACK and scipy comparisons.

use super::support::{deck_tight, lre, median};
use crate::optim::{
    minimize, Bounds, EvalFailure, JacobianMethod, Residuals, Settings, Statistics,
};

/// One certified NIST problem.
pub struct Nist {
    pub name: &'static str,
    /// Per parameter: start 1, start 2, certified value, certified std. dev.
    pub params: Vec<[f64; 4]>,
    pub rss: f64,
    /// Data rows: `[y, x]` or `[y, x1, x2]`.
    pub rows: Vec<Vec<f64>>,
    model: fn(&[f64], &[f64]) -> f64,
    log_response: bool,
    /// Round the parameters to 16 significant digits before evaluating (see
    /// [`run_all`]).
    pub round16: bool,
}

impl Nist {
    /// Starting point 1 or 2.
    pub fn start(&self, k: usize) -> Vec<f64> {
        self.params.iter().map(|v| v[k - 1]).collect()
    }

    /// The smallest LRE of `x` against the certified values.
    pub fn min_lre(&self, x: &[f64]) -> f64 {
        x.iter()
            .zip(&self.params)
            .map(|(&x, c)| lre(x, c[2]))
            .fold(f64::INFINITY, f64::min)
    }
}

impl Residuals for Nist {
    fn n_params(&self) -> usize {
        self.params.len()
    }
    fn n_residuals(&self) -> usize {
        self.rows.len()
    }
    fn eval(&self, b: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
        let rounded: Vec<f64>;
        let b = if self.round16 {
            rounded = b
                .iter()
                .map(|v| format!("{v:.15e}").parse().unwrap())
                .collect();
            &rounded[..]
        } else {
            b
        };
        for (o, row) in out.iter_mut().zip(&self.rows) {
            let y = if self.log_response {
                row[0].ln()
            } else {
                row[0]
            };
            *o = y - (self.model)(b, &row[1..]);
        }
        Ok(())
    }
}

const PI: f64 = std::f64::consts::PI;

/// The model of each problem, transcribed from the file headers.
fn model(name: &str) -> fn(&[f64], &[f64]) -> f64 {
    match name {
        "Misra1a" | "BoxBOD" => |b, x| b[0] * (1.0 - (-b[1] * x[0]).exp()),
        "Chwirut1" | "Chwirut2" => |b, x| (-b[0] * x[0]).exp() / (b[1] + b[2] * x[0]),
        "Lanczos1" | "Lanczos2" | "Lanczos3" => |b, x| {
            b[0] * (-b[1] * x[0]).exp() + b[2] * (-b[3] * x[0]).exp() + b[4] * (-b[5] * x[0]).exp()
        },
        "Gauss1" | "Gauss2" | "Gauss3" => |b, x| {
            let x = x[0];
            b[0] * (-b[1] * x).exp()
                + b[2] * (-(x - b[3]).powi(2) / (b[4] * b[4])).exp()
                + b[5] * (-(x - b[6]).powi(2) / (b[7] * b[7])).exp()
        },
        "DanWood" => |b, x| b[0] * x[0].powf(b[1]),
        "Misra1b" => |b, x| b[0] * (1.0 - (1.0 + b[1] * x[0] / 2.0).powi(-2)),
        "Kirby2" => |b, x| {
            let x = x[0];
            (b[0] + b[1] * x + b[2] * x * x) / (1.0 + b[3] * x + b[4] * x * x)
        },
        "Hahn1" | "Thurber" => |b, x| {
            let x = x[0];
            (b[0] + b[1] * x + b[2] * x * x + b[3] * x * x * x)
                / (1.0 + b[4] * x + b[5] * x * x + b[6] * x * x * x)
        },
        "Nelson" => |b, x| b[0] - b[1] * x[0] * (-b[2] * x[1]).exp(),
        "MGH17" => |b, x| b[0] + b[1] * (-x[0] * b[3]).exp() + b[2] * (-x[0] * b[4]).exp(),
        "Misra1c" => |b, x| b[0] * (1.0 - (1.0 + 2.0 * b[1] * x[0]).powf(-0.5)),
        "Misra1d" => |b, x| b[0] * b[1] * x[0] / (1.0 + b[1] * x[0]),
        "Roszman1" => |b, x| b[0] - b[1] * x[0] - (b[2] / (x[0] - b[3])).atan() / PI,
        "ENSO" => |b, x| {
            let w = 2.0 * PI * x[0];
            b[0] + b[1] * (w / 12.0).cos()
                + b[2] * (w / 12.0).sin()
                + b[4] * (w / b[3]).cos()
                + b[5] * (w / b[3]).sin()
                + b[7] * (w / b[6]).cos()
                + b[8] * (w / b[6]).sin()
        },
        "MGH09" => |b, x| {
            let x = x[0];
            b[0] * (x * x + x * b[1]) / (x * x + x * b[2] + b[3])
        },
        "Rat42" => |b, x| b[0] / (1.0 + (b[1] - b[2] * x[0]).exp()),
        "MGH10" => |b, x| b[0] * (b[1] / (x[0] + b[2])).exp(),
        "Eckerle4" => |b, x| (b[0] / b[1]) * (-0.5 * ((x[0] - b[2]) / b[1]).powi(2)).exp(),
        "Rat43" => |b, x| b[0] / (1.0 + (b[1] - b[2] * x[0]).exp()).powf(1.0 / b[3]),
        "Bennett5" => |b, x| b[0] * (b[1] + x[0]).powf(-1.0 / b[2]),
        other => panic!("no model for {other}"),
    }
}

fn file(name: &str) -> &'static str {
    macro_rules! f {
        ($($n:literal),*) => {
            match name {
                $($n => include_str!(concat!("../../../tests/data/nist-strd/", $n, ".dat")),)*
                other => panic!("no file {other}"),
            }
        };
    }
    f!(
        "Misra1a", "Chwirut2", "Chwirut1", "Lanczos3", "Gauss1", "Gauss2", "DanWood", "Misra1b",
        "Kirby2", "Hahn1", "Nelson", "MGH17", "Lanczos1", "Lanczos2", "Gauss3", "Misra1c",
        "Misra1d", "Roszman1", "ENSO", "MGH09", "Thurber", "BoxBOD", "Rat42", "MGH10", "Eckerle4",
        "Rat43", "Bennett5"
    )
}

/// All 27 problems in NIST's order of difficulty (lower, average, higher).
pub const NAMES: [&str; 27] = [
    "Misra1a", "Chwirut2", "Chwirut1", "Lanczos3", "Gauss1", "Gauss2", "DanWood", "Misra1b",
    "Kirby2", "Hahn1", "Nelson", "MGH17", "Lanczos1", "Lanczos2", "Gauss3", "Misra1c", "Misra1d",
    "Roszman1", "ENSO", "MGH09", "Thurber", "BoxBOD", "Rat42", "MGH10", "Eckerle4", "Rat43",
    "Bennett5",
];

/// Parse a NIST StRD nonlinear regression file.
pub fn load(name: &'static str) -> Nist {
    let text = file(name);
    let mut params = Vec::new();
    let mut rss = f64::NAN;
    let mut rows = Vec::new();
    let mut data_headers = 0;
    for line in text.lines() {
        let t = line.trim();
        if data_headers >= 2 {
            let nums: Vec<f64> = t
                .split_whitespace()
                .filter_map(|w| w.parse().ok())
                .collect();
            if !nums.is_empty() {
                rows.push(nums);
            }
            continue;
        }
        if t.starts_with("Data:") {
            data_headers += 1;
            continue;
        }
        if let Some(rest) = t.strip_prefix("Residual Sum of Squares:") {
            rss = rest.trim().parse().expect("RSS");
        }
        // Parameter lines: "b1 =   25   0.25   1.92E-01  1.14E-02".
        if let Some((lhs, rhs)) = t.split_once('=') {
            let lhs = lhs.trim();
            if lhs.len() >= 2 && lhs.starts_with('b') && lhs[1..].parse::<usize>().is_ok() {
                let v: Vec<f64> = rhs.split_whitespace().map(|w| w.parse().unwrap()).collect();
                assert_eq!(v.len(), 4, "{name}: {t}");
                params.push([v[0], v[1], v[2], v[3]]);
            }
        }
    }
    Nist {
        name,
        params,
        rss,
        rows,
        model: model(name),
        log_response: name == "Nelson",
        round16: false,
    }
}

/// NL2SOL's own internal tolerances (what Dakota passes for `-1`):
/// `RFCTOL` = max(1e-10, ε^(2/3)) = 1e-10, `XCTOL` = √ε, `XFTOL` = 100ε
/// (NL2SOL `DV7DFL`); forward differences with relative step 1e-7; generous
/// limits.
pub fn tight() -> Settings {
    Settings {
        convergence_tolerance: 1e-10,
        x_conv_tol: f64::EPSILON.sqrt(),
        false_conv_tol: 100.0 * f64::EPSILON,
        fd_step: 1e-7,
        jacobian: JacobianMethod::ForwardDifference,
        max_iterations: 1000,
        max_function_evaluations: 5000,
        ..Settings::default()
    }
}

/// Run all 54 cases; returns (solved, median total evaluations, failures)
/// and prints one line per case when `table` is set.
///
/// With `round16` every evaluation sees the parameters rounded to 16
/// significant digits, as a driver reading Dakota's parameters file written
/// with `output_precision 16` does (the decks of `scripts/nist-decks`).
fn run_all(settings: &Settings, table: bool, round16: bool) -> (usize, f64, Vec<String>) {
    let mut solved = 0;
    let mut evals = Vec::new();
    let mut failures = Vec::new();
    if table {
        println!(
            "{:<9} {:>5} {:>6} {:>6} {:>6} {:>5}  termination",
            "problem", "start", "LRE", "f-evl", "total", "iter"
        );
    }
    for name in NAMES {
        let mut p = load(name);
        p.round16 = round16;
        for start in 0..2 {
            let x0 = p.start(start + 1);
            let rep = minimize(&p, &x0, &Bounds::unbounded(x0.len()), settings).unwrap();
            let min_lre = p.min_lre(&rep.x);
            if min_lre >= 4.0 {
                solved += 1;
            } else {
                failures.push(format!("{name}/{}", start + 1));
            }
            evals.push(rep.evaluations.total());
            if table {
                println!(
                    "{:<9} {:>5} {:>6.2} {:>6} {:>6} {:>5}  {:?}",
                    name,
                    start + 1,
                    min_lre,
                    rep.evaluations.function,
                    rep.evaluations.total(),
                    rep.iterations,
                    rep.termination
                );
            }
        }
    }
    (solved, median(&mut evals), failures)
}

#[test]
fn parser_reads_every_file() {
    // Counts of parameters and observations from the NIST headers.
    let expected: [(&str, usize, usize); 27] = [
        ("Misra1a", 2, 14),
        ("Chwirut2", 3, 54),
        ("Chwirut1", 3, 214),
        ("Lanczos3", 6, 24),
        ("Gauss1", 8, 250),
        ("Gauss2", 8, 250),
        ("DanWood", 2, 6),
        ("Misra1b", 2, 14),
        ("Kirby2", 5, 151),
        ("Hahn1", 7, 236),
        ("Nelson", 3, 128),
        ("MGH17", 5, 33),
        ("Lanczos1", 6, 24),
        ("Lanczos2", 6, 24),
        ("Gauss3", 8, 250),
        ("Misra1c", 2, 14),
        ("Misra1d", 2, 14),
        ("Roszman1", 4, 25),
        ("ENSO", 9, 168),
        ("MGH09", 4, 11),
        ("Thurber", 7, 37),
        ("BoxBOD", 2, 6),
        ("Rat42", 3, 9),
        ("MGH10", 3, 16),
        ("Eckerle4", 3, 35),
        ("Rat43", 4, 15),
        ("Bennett5", 3, 154),
    ];
    for (name, p, obs) in expected {
        let prob = load(name);
        assert_eq!(prob.params.len(), p, "{name} parameters");
        assert_eq!(prob.rows.len(), obs, "{name} observations");
        assert!(prob.rss.is_finite());
    }
}

/// The models are transcribed correctly: at the certified parameters the
/// residual sum of squares equals the certified RSS. Tolerance: relative
/// 1e-8 (certified values carry 11 significant digits; the RSS is
/// stationary in the parameters, so the rounding of b enters quadratically),
/// and absolute 1e-20 for the near-zero Lanczos1 RSS (1.4e-25).
#[test]
fn certified_parameters_reproduce_certified_rss() {
    for name in NAMES {
        let p = load(name);
        let b: Vec<f64> = p.params.iter().map(|v| v[2]).collect();
        let mut r = vec![0.0; p.rows.len()];
        p.eval(&b, &mut r).unwrap();
        let rss: f64 = r.iter().map(|v| v * v).sum();
        let ok = ((rss - p.rss) / p.rss).abs() < 1e-8 || (rss - p.rss).abs() < 1e-20;
        assert!(ok, "{}: RSS {rss:e} vs certified {:e}", p.name, p.rss);
    }
}

/// All 54 cases (27 problems × 2 starts), LRE ≥ 4 in every parameter.
/// Reference points: Dakota NL2SOL 49/54, scipy `trf` 52/54, MINPACK `lm`
/// 51/54. Three configurations (table printed for the first; run with
/// `--nocapture`), other tolerances NL2SOL-internal:
///
/// * A — central differences (step 1e-7), `convergence_tolerance` 1e-12:
///   **54/54**, median 103 evaluations (FD included);
/// * B — central differences, `convergence_tolerance` 1e-10: 54/54, median
///   102;
/// * C — forward differences (step 1e-7), `convergence_tolerance` 1e-10:
///   54/54, median 55.5 (54 before NL2SOL's first iteration; the deck
///   settings of `nist_strd_deck_settings` give 54).
///
/// Before the augmented model, A was 53/54 (BoxBOD start 1, lost on its
/// first step) and C 49/54 (Hahn1 ×2, ENSO ×2, MGH09 start 1): ENSO's
/// Gauss–Newton iteration converges linearly (ρ ≈ 0.36 on every step) and
/// the tests stopped it short; the quasi-Newton `S` makes it superlinear.
#[test]
fn nist_strd_all_54_cases() {
    let a = Settings {
        convergence_tolerance: 1e-12,
        jacobian: JacobianMethod::CentralDifference,
        ..tight()
    };
    let b = Settings {
        jacobian: JacobianMethod::CentralDifference,
        ..tight()
    };
    let c = tight();
    let (sa, ma, fa) = run_all(&a, true, false);
    let (sb, mb, fb) = run_all(&b, false, false);
    let (sc, mc, fc) = run_all(&c, false, false);
    println!("A central, rfctol 1e-12: solved {sa}/54, median evaluations {ma}, failed {fa:?}");
    println!("B central, rfctol 1e-10: solved {sb}/54, median evaluations {mb}, failed {fb:?}");
    println!("C forward, rfctol 1e-10: solved {sc}/54, median evaluations {mc}, failed {fc:?}");
    assert!(sa >= 54, "A: {fa:?}");
    assert!(sb >= 54, "B: {fb:?}");
    assert!(sc >= 54, "C: {fc:?}");
}

/// Standard errors against NIST's certified standard deviations (which are
/// `√(s² (JᵀJ)⁻¹)_jj` at the certified solution), on a sample of problems of
/// each difficulty. Tolerance LRE ≥ 4: the final Jacobian is a forward
/// difference with relative step 1e-7, i.e. accurate to about 1e-7 relative
/// for smooth models, and the covariance inherits that error amplified by
/// the conditioning of `JᵀJ`.
#[test]
fn standard_errors_match_certified_standard_deviations() {
    let settings = tight();
    for name in [
        "Misra1a", "Chwirut2", "DanWood", "Kirby2", "Nelson", "Misra1c", "Thurber", "Rat43",
    ] {
        let p = load(name);
        let x0: Vec<f64> = p.params.iter().map(|v| v[1]).collect();
        let rep = minimize(&p, &x0, &Bounds::unbounded(x0.len()), &settings).unwrap();
        let Statistics::Available(st) = &rep.statistics else {
            panic!("{name}: statistics unavailable: {:?}", rep.statistics);
        };
        assert_eq!(st.dof, p.rows.len() - p.params.len());
        for (j, c) in p.params.iter().enumerate() {
            let l = lre(st.standard_errors[j], c[3]);
            assert!(
                l >= 4.0,
                "{name} b{}: se {} vs {} (LRE {l:.1})",
                j + 1,
                st.standard_errors[j],
                c[3]
            );
        }
        // Residual standard deviation √s² against the certified RSS.
        let s = (p.rss / st.dof as f64).sqrt();
        assert!(
            lre(st.residual_variance.sqrt(), s) >= 6.0,
            "{name} residual sd"
        );
    }
}

/// The settings of the decks of `scripts/nist-decks`, which leave
/// `x_conv_tol` at Dakota's 1e-5 (the table in `docs/nist.md` runs the same
/// decks through the binary and the real Dakota): `tight` =
/// `convergence_tolerance 1e-10`, `fd_step_size 1e-7` forward, limits 1000 /
/// 5000; `central` the same with central differences; the parameters are
/// rounded to the 16 digits the decks' parameters file carries. Issue 3's
/// target: ≥ 52/54 (Dakota NL2SOL 49/54 on the tight decks) with a median
/// evaluation count no higher than Dakota's on the same decks (55.5 forward,
/// 103 central, `docs/nist.md`; FD and the final statistics Jacobian
/// included on both sides); reached: 54/54 both, medians 54 and 93.5.
/// MGH17 start 1 is chaotic in its first steps (trial points with
/// non-finite residuals, then a near-singular valley): a 1e-16 perturbation
/// changes its path, and Dakota fails it (singular convergence); it is not
/// among the guarded cases. Regression guards for the solver changes
/// measured on this suite: the FD floor relative to the start (Hahn1 both
/// starts), the component-wise x-convergence test (MGH09 start 1), the
/// cautious `Δ₀` and the limit of two radius increases per iteration (BoxBOD
/// and Bennett5 start 1) and the augmented model (ENSO both starts).
#[test]
fn nist_strd_deck_settings() {
    let tight = deck_tight();
    let central = Settings {
        jacobian: JacobianMethod::CentralDifference,
        ..tight.clone()
    };
    // OPTIM_TABLE=1 prints one line per case.
    let table = std::env::var_os("OPTIM_TABLE").is_some();
    let (st, mt, ft) = run_all(&tight, table, true);
    let (sc, mc, fc) = run_all(&central, table, true);
    println!("tight (forward): solved {st}/54, median evaluations {mt}, failed {ft:?}");
    println!("tight-central: solved {sc}/54, median evaluations {mc}, failed {fc:?}");
    for case in [
        "Hahn1/1",
        "Hahn1/2",
        "MGH09/1",
        "BoxBOD/1",
        "Bennett5/1",
        "ENSO/1",
        "ENSO/2",
    ] {
        assert!(!ft.iter().any(|f| f == case), "tight: {case} failed");
    }
    assert!(st >= 53, "tight: {ft:?}");
    assert!(sc >= 53, "central: {fc:?}");
    // Dakota 6.24's medians on the same decks (docs/nist.md).
    assert!(mt <= 55.5, "tight median {mt}");
    assert!(mc <= 103.0, "central median {mc}");
}

/// Solve `name` from certified start `start` with the `tight` deck settings
/// and check that it is solved (LRE ≥ 4) within twice `dakota`, the driver
/// evaluations Dakota 6.24's NL2SOL needed on the same deck (`docs/nist.md`).
fn within_twice_dakota(name: &'static str, start: usize, dakota: usize) {
    let mut p = load(name);
    p.round16 = true;
    let x0 = p.start(start);
    let rep = minimize(&p, &x0, &Bounds::unbounded(x0.len()), &deck_tight()).unwrap();
    let total = rep.evaluations.total();
    let l = p.min_lre(&rep.x);
    assert!(l >= 4.0, "{name}-{start}: LRE {l:.1}");
    assert!(
        total <= 2 * dakota,
        "{name}-{start}: {total} evaluations, Dakota {dakota}"
    );
}

/// Bennett5 from both starts (issue 13; Dakota 38 and 26). NL2SOL's small
/// first radius keeps the first steps out of the long curved valley at
/// b₁ ≈ −3000 that MINPACK's relative radius leads into (380 / 352
/// evaluations along it).
#[test]
fn bennett5_within_twice_dakota() {
    within_twice_dakota("Bennett5", 1, 38);
    within_twice_dakota("Bennett5", 2, 26);
}

/// The curved valleys of Lanczos1–3 from start 1 (issue 13; Dakota 453, 359
/// and 304). Before the geodesic correction the built-in solver took 1,189,
/// 1,143 and 1,152 while it crawled along the valley with steps of a fixed
/// radius.
#[test]
fn lanczos_start_1_within_twice_dakota() {
    for (name, dakota) in [("Lanczos1", 453), ("Lanczos2", 359), ("Lanczos3", 304)] {
        within_twice_dakota(name, 1, dakota);
    }
}
