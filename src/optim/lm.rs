//! The bounded Levenberg–Marquardt iteration (see the module docs of
//! [`optim`](super) for the method and its references).

use super::bounds::Bounds;
use super::error::OptimError;
use super::fd;
use super::problem::Residuals;
use super::qr::{enorm, lmpar, qrsolv, QrFactor};
use super::report::{
    BoundState, EvaluationCounts, IterationRecord, NoObserver, Observer, Report, Termination,
};
use super::secant::{secant_update, SymEigen};
use super::settings::{JacobianMethod, Settings};
use super::stats::{statistics_colmajor, Statistics, StatisticsUnavailable};

/// Acceptance threshold on `ρ = actual / predicted reduction` (MINPACK 1e-4).
const ACCEPT_RATIO: f64 = 1e-4;
/// NL2SOL's `FUZZ` (`DV7DFL`): switch models when the other model's error
/// in the predicted reduction, times this, is below the current model's.
const SWITCH_FUZZ: f64 = 1.5;
/// At most this many radius increases within one iteration (NL2SOL's
/// "recompute the step with a larger radius", `IRC = 5`, has no limit).
/// Unlimited, BoxBOD start 1 enlarged its first step six times (×4 each) and
/// threw `b₂` to ~110, where the column of `J` for `b₂` vanishes and the
/// run ends in false convergence; with 2 it is solved. Measured on the
/// survey of `src/optim/tests/survey.rs` (NIST solved, tight / central):
/// 0 → 53 / 53 (NIST median 63 evaluations, above Dakota's 55.5), 1 → 53 /
/// 53, **2 → 54 / 54**, 3 → 53 / 53, unlimited → 52 / 52; the MGH median is
/// 66 for all of them.
/// Exempting the enlargements of a bent step (see [`CURVATURE_MAX_RATIO`])
/// from the cap, which in Bennett5's valley stops a step that still gains
/// as predicted (ρ ≈ 1.00 at 0.4, 1.6 and 6.4), was measured on the survey
/// (cap 3, 4 or none for bent steps, the same from 4 on): total evaluations
/// on the cases both solvers solve `tight` 9,669 → 9,273, `tight-central`
/// 17,411 → 16,812, `defaults` 4,201 → 4,009, nothing lost, Bennett5 380 /
/// 352 → 194 / 155 (`tight`), but MGH17 start 1 `tight-central` 850 →
/// 2,331. Not adopted: with the NL2SOL start below it loses MGH17 start 1.
/// This cap holds in the attempt started with MINPACK's scale
/// ([`StartScaling::ColumnNorms`]); see
/// [`MAX_RADIUS_INCREASES_NL2SOL_START`] for the other.
const MAX_RADIUS_INCREASES: i32 = 2;
/// The cap on radius increases per iteration in the attempt started with
/// NL2SOL's scale and radius ([`StartScaling::Nl2sol`]), whose absolute first
/// radius 1/1.1 is far below the problem's scale when the residuals are
/// large (NIST MGH10: ‖r₀‖ ≈ 6.7e7), so that the radius must grow by many
/// factors of 4 within an iteration, as NL2SOL (no cap) lets it. Swept on
/// the survey of `src/optim/tests/survey.rs` (with the second chance of
/// [`second_chance`]; total evaluations on the cases both solvers solve
/// `tight` / `tight-central` / `defaults`, cases lost in all three): 2 →
/// 9,023 / 16,610 / 3,902, MGH10 start 1 (the first attempt ends at the
/// iteration limit instead of in singular convergence); 3 → 8,930 /
/// 16,399 / 3,892, MGH10 and MGH17 start 1; 4 → 8,900 / 16,289 / 3,871,
/// MGH10 start 1; 5 → 8,825 / 16,179 / 3,861, none; 6 → 8,900 / 16,342 /
/// 3,880, none; **7, 8, 10 → 8,878 / 16,248 / 3,880, none**; 12 and
/// unlimited → the same totals, MGH10 start 1 (iteration limit again).
/// Bennett5 takes 34 / 27 evaluations for every value. Re-measured with the
/// first-radius exception of [`nl2sol_first_radius`] and the bend after a
/// rejected trial: 2 → MGH10 and MGH17 start 1 lost, 4 → MGH10 start 1
/// lost, **8 → 8,686 / 15,803 / 3,698, none**.
const MAX_RADIUS_INCREASES_NL2SOL_START: i32 = 8;
/// NL2SOL's `TUNER1`: a step with `ρ ≤ 0.1` is poor.
const POOR_RATIO: f64 = 0.1;
/// Geodesic acceleration (Transtrum & Sethna 2012, "Improvements to the
/// Levenberg–Marquardt algorithm for nonlinear least-squares minimization",
/// arXiv:1201.5885): the correction `½a`, `a = −(JᵀJ + λDᵀD)⁻¹Jᵀr_vv`, is
/// added to the step `v` only while `2‖D·½a‖ ≤ α‖Dv‖` (their α = 0.75).
/// `r_vv` is not evaluated: `r(x + s) = r + Js + ½r_ss + O(‖s‖³)` gives it
/// from the last evaluated trial `s`, and for a step `v` within
/// [`CURVATURE_MIN_COSINE`] of `s`'s direction, `r_vv ≈ (‖Dv‖/‖Ds‖)² r_ss`.
/// So the correction costs no evaluation.
const CURVATURE_MAX_RATIO: f64 = 0.75;
/// The step must point within this cosine (scaled norm) of the direction
/// along which `r_ss` was measured. Measured with the survey of
/// `src/optim/tests/survey.rs` (tight, total evaluations on the cases
/// both solvers solve): 0.8 → 9,898, **0.9 → 9,669**, 0.95 → 8,249 but MGH17
/// start 1 lost.
const CURVATURE_MIN_COSINE: f64 = 0.9;
/// Trust-region shrink factor after a failed trial evaluation.
const FAILURE_SHRINK: f64 = 0.25;
/// `Δ₀ = factor·‖D x₀‖` (MINPACK's `factor`, documented range 0.1–100),
/// floored by [`INITIAL_RADIUS_FLOOR`].
/// 0.1, the cautious end of MINPACK's range, lets the first step change `x`
/// by at most a tenth of its size in the scaled norm; NL2SOL starts small
/// too (`LMAX0 = 1`) and lets the radius grow up to fourfold per step.
/// MINPACK's usual 100 let BoxBOD's first step throw `b₂` to ~110, where
/// `exp(−b₂x)` vanishes; with 1, BoxBOD and Bennett5 start 1 are lost (see
/// [`Settings::initial_trust_radius`] for the measurements). Re-swept with
/// the curvature step (survey, `tight`, total evaluations on the cases both
/// solvers solve, Bennett5 start 1 / 2 in brackets): 0.01 → 8,949 (43 / 156),
/// 0.05 → 9,339 (30 / 33), 0.2 → 9,216 (28 / 32), each losing NIST MGH10 and
/// MGH17 start 1 to singular convergence; 0.09 also loses Lanczos1–3 start 1
/// and Box 3-D,
/// 0.12 MGH17 start 1; **0.1 → 9,669 (380 / 352)** and 0.11 → 9,394
/// (351 / 380) lose none. Bennett5's count is a matter of which side of its
/// valley the first steps land on, and so are those losses (docs/nist.md).
/// These sweeps are of the rule alone; it is now the rule of the second
/// attempt ([`second_chance`]) and the bound under which the first attempt
/// takes a Gauss–Newton step ([`nl2sol_first_radius`]).
const INITIAL_RADIUS_FACTOR: f64 = 0.1;
/// Floor of `Δ₀` in the scaled norm `‖D s‖`, which has the units of the
/// residuals (`D` holds the column norms of `J`): NL2SOL's own initial bound
/// is this kind of absolute radius (`LMAX0/(1 + PHMXFC)` = 1/1.1). With the
/// floor, problems whose residuals are small beside `‖D x₀‖`'s tenth (the
/// MGH functions) start with steps of NL2SOL's size, and large-residual ones
/// (most NIST problems) keep the relative rule. Measured with the survey of
/// `src/optim/tests/survey.rs` (`Δ₀ = max(floor, 0.1‖D x₀‖)`): every floor
/// from 0.2 to 1.5 solves 54/54 NIST and 35/35 MGH in all three deck
/// variants and is worse than Dakota on no case; without it (or with 0.03
/// or 0.1) the trigonometric function ends in its local minimum. The medians
/// decide within that range (tight NIST / MGH, Dakota 55.5 / 79): 0.2 → 55 /
/// 60, **0.3 → 54 / 60**, 0.5 → 54 / 64, 0.7 → 54 / 66, 1/1.1 → 58.5 / 66,
/// 1.5 → 57.5 / 78.
const INITIAL_RADIUS_FLOOR: f64 = 0.3;
/// NL2SOL's first radius `LMAX0/(1 + PHMXFC)` (`LMAX0 = 1`, `PHMXFC = 0.1`).
const NL2SOL_INITIAL_RADIUS: f64 = 1.0 / 1.1;

/// The bounded Levenberg–Marquardt solver: holds validated settings; the
/// problem and the iteration state are separate.
#[derive(Debug, Clone, PartialEq)]
pub struct Solver {
    settings: Settings,
}

impl Solver {
    /// A solver with the given settings (checked by [`Settings::validate`]).
    pub fn new(settings: Settings) -> Result<Self, OptimError> {
        settings.validate()?;
        Ok(Self { settings })
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Minimise `½‖r(x)‖²` over `bounds`, starting at `x0` (which must lie
    /// inside the bounds), reporting progress to `observer`.
    ///
    /// Errors only for invalid input; the outcome of the iteration, including
    /// failed evaluations, is in the returned [`Report`].
    pub fn minimize<P, O>(
        &self,
        problem: &P,
        x0: &[f64],
        bounds: &Bounds,
        observer: &mut O,
    ) -> Result<Report, OptimError>
    where
        P: Residuals + ?Sized,
        O: Observer + ?Sized,
    {
        validate_input(problem, x0, bounds, &self.settings)?;
        let mut run = Run::new(problem, bounds, &self.settings, x0.len());
        let first = run.solve(x0, observer, StartScaling::Nl2sol);
        if !second_chance(&first.termination, run.plateau) {
            return Ok(first);
        }
        let second = run.solve(x0, observer, StartScaling::ColumnNorms);
        let better = match (first.cost, second.cost) {
            (Some(a), Some(b)) if a < b => first,
            _ => second,
        };
        Ok(Report {
            iterations: run.iterations,
            jacobian_evaluations: run.jacobian_evaluations,
            evaluations: run.counts,
            ..better
        })
    }
}

/// Convenience: [`Solver::minimize`] without an observer.
pub fn minimize<P: Residuals + ?Sized>(
    problem: &P,
    x0: &[f64],
    bounds: &Bounds,
    settings: &Settings,
) -> Result<Report, OptimError> {
    Solver::new(settings.clone())?.minimize(problem, x0, bounds, &mut NoObserver)
}

/// The scale and radius of the first iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StartScaling {
    /// NL2SOL's (`DD7UPD`, `DG7LIT`): `D` the column maxima `max_k |J_kj|`
    /// and the absolute radius `LMAX0/(1 + PHMXFC)` = 1/1.1; from the second
    /// iteration on the column norms, with `Δ` carried over in proportion
    /// to `‖D s‖` of the first step.
    Nl2sol,
    /// MINPACK's: `D` the column norms, `Δ₀ = max(0.1‖D x₀‖, 0.3)`.
    ColumnNorms,
}

/// Whether a first attempt (started with [`StartScaling::Nl2sol`]) that
/// ended this way is run again from the start with
/// [`StartScaling::ColumnNorms`] (the evaluations of both attempts count,
/// `r(x₀)` and `J(x₀)` are not evaluated again, the iteration and evaluation
/// limits are shared, and the attempt that ends lower is reported):
/// after singular convergence, and after false convergence on a plateau
/// (`plateau`: a column of `J` at the end fell below √ε of its size at x₀,
/// so a parameter no longer moves the residuals).
///
/// NL2SOL's first iteration (column maxima, small absolute radius) keeps
/// Bennett5's first steps on the side of its curved valley that leads to
/// the solution (34 / 27 evaluations from start 1 / 2 against Dakota's 38 /
/// 26; MINPACK's scale and relative radius take 380 / 352 along the
/// valley), but sends NIST MGH10 start 1 into singular convergence at
/// f ≈ 3.9e9 (`b₂ ≈ −3.3e6`) and BoxBOD start 1 into false convergence at
/// `b₂ ≈ 38.7`, where the column of `J` for `b₂` vanishes (`e^{−b₂x}`).
/// Neither is a solution, so both are restarted from `x₀` the MINPACK way,
/// which solves them. False convergence elsewhere is NL2SOL's honest end
/// in a flat valley or at a minimum that the tests cannot confirm (Watson
/// with n = 12 at f = 4.7e-10, the band calibration deck): a restart there
/// only repeats the work (Watson n = 12: 149 → 338 evaluations, Dakota
/// 169). The cost of a restart falls where singular convergence is the true
/// outcome: the rank-deficient MGH 33 / 34 (`tight`: 21 → 29, 15 → 35).
/// Survey, `tight` / `tight-central` / `defaults` (totals over the cases
/// both solvers solve; none lost): 9,669 / 17,411 / 4,201 with MINPACK's
/// start alone, 8,686 / 15,803 / 3,698 with this; restarting after every
/// false convergence changes only Watson n = 12 (338); after singular
/// convergence only, BoxBOD start 1 is lost.
fn second_chance(t: &Termination, plateau: bool) -> bool {
    match t {
        Termination::SingularConvergence => true,
        Termination::FalseConvergence => plateau,
        _ => false,
    }
}

/// The first radius of the attempt started the NL2SOL way: NL2SOL's
/// `LMAX0/(1 + PHMXFC)` = 1/1.1, unless the Gauss–Newton step (length
/// `newton` in the scaled norm) lies within MINPACK's cautious radius
/// `relative` = max(0.1‖D x₀‖, 0.3); then that radius, and the first step is
/// the Gauss–Newton step. The small radius is for a linear model that
/// extrapolates far (Bennett5's first Gauss–Newton step is far longer than
/// it); one whose minimiser is a small relative change of `x₀` needs no
/// growth from 1/1.1, which costs one evaluation per factor of 4 (Gauss1–3,
/// Misra1a/b, Kirby2: NIST median 56 without the exception, 54 with it).
/// Swept on the survey (the factor of `relative` 0.05 / 0.1 / 0.2 / 0.5 / 1,
/// `tight` totals on the cases both solvers solve): 8,711 / 8,686 / 8,682 /
/// 9,683 / 8,899; from 0.5 on Bennett5 start 1's Gauss–Newton step fits and
/// is taken (927 evaluations).
fn nl2sol_first_radius(relative: f64, newton: Option<f64>) -> f64 {
    match newton {
        Some(dn) if dn <= relative => relative,
        _ => NL2SOL_INITIAL_RADIUS,
    }
}

fn validate_input<P: Residuals + ?Sized>(
    problem: &P,
    x0: &[f64],
    bounds: &Bounds,
    settings: &Settings,
) -> Result<(), OptimError> {
    let n = problem.n_params();
    let m = problem.n_residuals();
    if n == 0 || m == 0 {
        return Err(OptimError::EmptyProblem {
            n_params: n,
            n_residuals: m,
        });
    }
    if x0.len() != n {
        return Err(OptimError::DimensionMismatch {
            what: "initial point",
            expected: n,
            found: x0.len(),
        });
    }
    if bounds.len() != n {
        return Err(OptimError::DimensionMismatch {
            what: "lower bounds",
            expected: n,
            found: bounds.len(),
        });
    }
    for (index, &value) in x0.iter().enumerate() {
        if !value.is_finite() {
            return Err(OptimError::StartNotFinite { index, value });
        }
        let (lower, upper) = (bounds.lower()[index], bounds.upper()[index]);
        if value < lower || value > upper {
            return Err(OptimError::StartOutsideBounds {
                index,
                value,
                lower,
                upper,
            });
        }
    }
    if settings.jacobian == JacobianMethod::Analytic && !problem.has_jacobian() {
        return Err(OptimError::NoAnalyticJacobian);
    }
    Ok(())
}

/// Which quadratic model of `½‖r(x + s)‖²` the step is taken from (NL2SOL's
/// model switching, Dennis, Gay & Welsch 1981).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ModelKind {
    /// `½‖r + J s‖²`: Hessian `JᵀJ`.
    GaussNewton,
    /// `½‖r‖² + gᵀs + ½ sᵀ(JᵀJ + S)s` with the secant `S`.
    Augmented,
}

impl ModelKind {
    fn other(self) -> Self {
        match self {
            Self::GaussNewton => Self::Augmented,
            Self::Augmented => Self::GaussNewton,
        }
    }
}

/// The augmented model on the free set, scaled: `Ĥ = D⁻¹(JᵀJ + S)D⁻¹`,
/// `ĝ = D⁻¹g`.
struct Augmented {
    eigen: SymEigen,
    grad: Vec<f64>,
}

/// The linearised model on the current free set: pivoted QR of the free
/// columns of `J` and `Qᵀ r`; for the augmented model also the scaled
/// `JᵀJ + S` of the free set.
struct Model {
    free: Vec<usize>,
    qr: QrFactor,
    qtf: Vec<f64>,
    diag: Vec<f64>,
    aug: Option<Augmented>,
}

/// Everything [`Model::new`] needs besides the free set.
struct ModelInput<'a> {
    jac: &'a [f64],
    m: usize,
    n: usize,
    r: &'a [f64],
    diag: &'a [f64],
    grad: &'a [f64],
    smat: &'a [f64],
}

impl Model {
    fn new(inp: &ModelInput, free: Vec<usize>, kind: ModelKind) -> Self {
        let (jac, m, r, diag) = (inp.jac, inp.m, inp.r, inp.diag);
        let k = free.len();
        // Pad with zero rows when m < k (an under-determined problem); zero
        // rows change neither the least-squares problem nor its solution.
        let rows = m.max(k);
        let mut a = vec![0.0; rows * k];
        for (c, &j) in free.iter().enumerate() {
            a[c * rows..c * rows + m].copy_from_slice(&jac[j * m..(j + 1) * m]);
        }
        let qr = QrFactor::new(rows, k, a);
        let mut rp = r.to_vec();
        rp.resize(rows, 0.0);
        let qtf = qr.qt_mul(&rp);
        let diag: Vec<f64> = free.iter().map(|&j| diag[j]).collect();
        let aug = (kind == ModelKind::Augmented).then(|| {
            let n = inp.n;
            let mut h = vec![0.0; k * k];
            for (a, &ja) in free.iter().enumerate() {
                for (b, &jb) in free.iter().enumerate().skip(a) {
                    let jtj: f64 = jac[ja * m..(ja + 1) * m]
                        .iter()
                        .zip(&jac[jb * m..(jb + 1) * m])
                        .map(|(x, y)| x * y)
                        .sum();
                    let v = (jtj + inp.smat[ja * n + jb]) / (diag[a] * diag[b]);
                    h[a * k + b] = v;
                    h[b * k + a] = v;
                }
            }
            Augmented {
                eigen: SymEigen::new(&h, k),
                grad: free
                    .iter()
                    .zip(&diag)
                    .map(|(&j, d)| inp.grad[j] / d)
                    .collect(),
            }
        });
        Self {
            free,
            qr,
            qtf,
            diag,
            aug,
        }
    }

    fn kind(&self) -> ModelKind {
        if self.aug.is_some() {
            ModelKind::Augmented
        } else {
            ModelKind::GaussNewton
        }
    }

    /// Fraction of `‖r‖²` the full step of this model would remove
    /// (NL2SOL's `NREDUC / F`): `gᵀH⁻¹g/‖r‖²`; `None` for an augmented
    /// model that is not positive definite (NL2SOL then has no relative
    /// function test).
    fn newton_fraction(&self, fnorm: f64) -> Option<f64> {
        match &self.aug {
            None => Some(self.gauss_newton_fraction(fnorm)),
            Some(a) => a
                .eigen
                .inverse_quadratic(&a.grad)
                .map(|q| q / (fnorm * fnorm)),
        }
    }

    /// The step of this model (free-set order) for radius `delta`: Moré's
    /// LM step for the Gauss–Newton model (`par` is the initial estimate on
    /// input and the parameter used on output), the exact trust-region step
    /// for the augmented model (`par` = its multiplier on output).
    fn model_step(&self, delta: f64, par: &mut f64) -> Vec<f64> {
        match &self.aug {
            None => self.step(delta, par),
            Some(a) => {
                let (s, lam) = a.eigen.trust_step(&a.grad, delta);
                *par = lam;
                s.iter().zip(&self.diag).map(|(v, d)| v / d).collect()
            }
        }
    }

    /// `‖D s_N‖` of this model's Newton step (the Gauss–Newton step, or
    /// the augmented model's when it is positive definite; NL2SOL's DST0).
    fn newton_norm(&self) -> Option<f64> {
        match &self.aug {
            None => {
                let mut par = 0.0;
                let p = self.step(f64::INFINITY, &mut par);
                let dp: Vec<f64> = p.iter().zip(&self.diag).map(|(a, d)| a * d).collect();
                Some(enorm(&dp))
            }
            Some(a) => a.eigen.newton_norm(&a.grad),
        }
    }

    /// Fraction of `‖r‖²` the full Gauss–Newton step would remove:
    /// `‖Q₁ᵀ r‖² / ‖r‖²` (NL2SOL's `NREDUC / F`).
    fn gauss_newton_fraction(&self, fnorm: f64) -> f64 {
        let q = enorm(&self.qtf) / fnorm;
        q * q
    }

    /// The LM step (in free-set order) for radius `delta`; `par` is the
    /// initial estimate on input and the parameter used on output.
    fn step(&self, delta: f64, par: &mut f64) -> Vec<f64> {
        let k = self.free.len();
        let mut r = self.qr.r.clone();
        let mut x = vec![0.0; k];
        lmpar(
            k,
            &mut r,
            &self.qr.ipvt,
            &self.diag,
            &self.qtf,
            delta,
            par,
            &mut x,
        );
        x.iter().map(|v| -v).collect()
    }

    /// Geodesic acceleration (free-set order) `a = −(JᵀJ + par·DᵀD)⁻¹ Jᵀ r_vv`
    /// for this model's `J` and the LM parameter `par` of the step.
    fn accel(&self, rvv: &[f64], par: f64) -> Vec<f64> {
        let k = self.free.len();
        let mut b = rvv.to_vec();
        b.resize(self.qr.m.max(k), 0.0);
        let qtb = self.qr.qt_mul(&b);
        let mut r = self.qr.r.clone();
        let d: Vec<f64> = self.diag.iter().map(|v| par.sqrt() * v).collect();
        let mut z = vec![0.0; k];
        let mut sdiag = vec![0.0; k];
        qrsolv(k, &mut r, &self.qr.ipvt, &d, &qtb, &mut z, &mut sdiag);
        z.iter().map(|v| -v).collect()
    }

    /// Fraction of `‖r‖²` the model predicts step `p` (free-set order) removes:
    /// `(‖r‖² − ‖r + J p‖²)/‖r‖²`, from `R` and `Qᵀr` without cancellation.
    fn predicted_fraction(&self, p: &[f64], fnorm: f64) -> f64 {
        let k = self.free.len();
        let r = &self.qr.r;
        let mut rp = vec![0.0; k];
        for c in 0..k {
            let pc = p[self.qr.ipvt[c]];
            for (i, v) in rp.iter_mut().enumerate().take(c + 1) {
                *v += r[i + c * k] * pc;
            }
        }
        let s: f64 = rp
            .iter()
            .zip(&self.qtf)
            .map(|(&a, &q)| a * (2.0 * q + a))
            .sum();
        -s / (fnorm * fnorm)
    }
}

/// `‖D v‖`.
fn scaled_norm(v: &[f64], diag: &[f64]) -> f64 {
    let dv: Vec<f64> = v.iter().zip(diag).map(|(a, d)| a * d).collect();
    enorm(&dv)
}

/// Relative step `max_j |x⁺_j − x_j| / (|x⁺_j| + |x_j|)`, over the
/// components not both zero.
///
/// NL2SOL's `RELDX` divides the largest *scaled* change `d_j|Δx_j|` by the
/// largest scaled magnitude `max_j d_j(|x_j| + |x⁺_j|)`: a parameter that is
/// small beside another (ENSO's phase coefficients beside its mean, MGH09's
/// `b₂`) can then still be changing in its third digit when the test passes.
/// The component-wise ratio asks every parameter to have settled to
/// `x_conv_tol` relative to itself, which is what "relative change in x" means
/// for each identified input; it is invariant to the units of each
/// parameter, as `RELDX` is.
fn reldx(x: &[f64], x1: &[f64]) -> f64 {
    let mut worst = 0.0_f64;
    for (&a, &b) in x.iter().zip(x1) {
        let den = a.abs() + b.abs();
        if den > 0.0 {
            worst = worst.max((b - a).abs() / den);
        }
    }
    worst
}

/// After a rejected trial: the step was already below `false_conv_tol`
/// (relative size `rel`), or the radius `delta` has shrunk to rounding level
/// beside `‖D x‖ = xnorm`; no smaller step is worth trying.
fn radius_exhausted(rel: f64, delta: f64, xnorm: f64, s: &Settings) -> bool {
    rel <= s.false_conv_tol || delta <= f64::EPSILON * xnorm || delta < f64::MIN_POSITIVE
}

/// `J v` (`J` column-major `m × n`).
fn j_mul(jac: &[f64], m: usize, v: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; m];
    for (j, &vj) in v.iter().enumerate() {
        if vj != 0.0 {
            for (o, &a) in out.iter_mut().zip(&jac[j * m..(j + 1) * m]) {
                *o += a * vj;
            }
        }
    }
    out
}

/// `Jᵀ w` (`J` column-major `m × n`).
fn jt_mul(jac: &[f64], m: usize, n: usize, w: &[f64]) -> Vec<f64> {
    (0..n)
        .map(|j| {
            jac[j * m..(j + 1) * m]
                .iter()
                .zip(w)
                .map(|(a, b)| a * b)
                .sum()
        })
        .collect()
}

/// The second derivative of the residuals along an evaluated step `s`,
/// `r_ss ≈ 2(r(x + s) − r − J s)`, for the geodesic correction.
struct Curvature {
    rss: Vec<f64>,
    step: Vec<f64>,
}

impl Curvature {
    fn new(r1: &[f64], r: &[f64], js: &[f64], step: &[f64]) -> Self {
        Self {
            rss: r1
                .iter()
                .zip(r)
                .zip(js)
                .map(|((a, b), c)| 2.0 * (a - b - c))
                .collect(),
            step: step.to_vec(),
        }
    }

    /// The correction `½a` (free-set order) for the step `v` (full-space,
    /// zero off the free set) with LM parameter `par`, or `None` when `v`
    /// is not along the measured direction or the correction is too large.
    fn correction(&self, model: &Model, v: &[f64], diag: &[f64], par: f64) -> Option<Vec<f64>> {
        let dv: Vec<f64> = v.iter().zip(diag).map(|(a, d)| a * d).collect();
        let ds: Vec<f64> = self.step.iter().zip(diag).map(|(a, d)| a * d).collect();
        let (vn, sn) = (enorm(&dv), enorm(&ds));
        if !(vn > 0.0 && sn > 0.0) {
            return None;
        }
        let cos = dv.iter().zip(&ds).map(|(a, b)| a * b).sum::<f64>() / (vn * sn);
        if cos.is_nan() || cos < CURVATURE_MIN_COSINE {
            return None;
        }
        let t = vn / sn;
        let c: Vec<f64> = model
            .accel(&self.rss, par)
            .iter()
            .map(|a| 0.5 * t * t * a)
            .collect();
        let dc: Vec<f64> = c.iter().zip(&model.diag).map(|(a, d)| a * d).collect();
        let cn = enorm(&dc);
        (cn.is_finite() && 2.0 * cn <= CURVATURE_MAX_RATIO * vn).then_some(c)
    }
}

/// What the next iteration needs from the last accepted step: the S update
/// and NL2SOL's gradient tests.
struct LastStep {
    step: Vec<f64>,
    /// `J_oldᵀ r_new`.
    jtr: Vec<f64>,
    /// The gradient `J_oldᵀ r_old` at the old point.
    g: Vec<f64>,
    /// The model Hessian times the step (`JᵀJ s`, plus `S s` for the
    /// augmented model).
    hs: Vec<f64>,
    /// Whether the ratio left MINPACK's radius unchanged (¼ < ρ < ¾).
    gradient_tests: bool,
}

/// A trial step that was evaluated and may be accepted: the point and its
/// residuals, the step and `J s`, and what the acceptance needs.
struct Trial {
    x: Vec<f64>,
    r: Vec<f64>,
    fnorm: f64,
    step: Vec<f64>,
    js: Vec<f64>,
    /// The model the step came from, and the one for the next iteration.
    kind: ModelKind,
    next_kind: ModelKind,
    /// Actual reduction as a fraction of `‖r‖²`, and actual / predicted.
    actual: f64,
    ratio: f64,
    par_used: f64,
    clamped: bool,
    /// Whether the relative-function test held for the model of the step.
    rfc: bool,
    /// The trust radius if this step is accepted.
    next_delta: f64,
    /// Whether NL2SOL's gradient tests may double the radius afterwards.
    gradient_tests: bool,
    /// Kept while a step with a larger radius is tried.
    enlarged: bool,
}

/// `S v` (`S` row-major `n × n`).
fn sym_mul(smat: &[f64], n: usize, v: &[f64]) -> Vec<f64> {
    (0..n)
        .map(|i| (0..n).map(|j| smat[i * n + j] * v[j]).sum())
        .collect()
}

/// `vᵀ S v` (`S` row-major `n × n`).
fn quad(smat: &[f64], n: usize, v: &[f64]) -> f64 {
    (0..n)
        .map(|i| v[i] * (0..n).map(|j| smat[i * n + j] * v[j]).sum::<f64>())
        .sum()
}

struct Run<'a, P: ?Sized> {
    problem: &'a P,
    bounds: &'a Bounds,
    s: &'a Settings,
    n: usize,
    m: usize,
    counts: EvaluationCounts,
    jacobian_evaluations: usize,
    iterations: usize,
    /// Typical magnitude of each parameter for the FD step floor: `|x₀_j|`,
    /// or 1 where the start is 0 (see [`fd`]).
    typical: Vec<f64>,
    /// `r(x₀)` and `J(x₀)` of the first attempt, reused by the second (the
    /// evaluation cache of `mlsm calibrate` would serve them too).
    start: Option<(Vec<f64>, Vec<f64>)>,
    plateau: bool,
}

impl<'a, P: Residuals + ?Sized> Run<'a, P> {
    fn new(problem: &'a P, bounds: &'a Bounds, s: &'a Settings, n: usize) -> Self {
        Self {
            problem,
            bounds,
            s,
            n,
            m: problem.n_residuals(),
            counts: EvaluationCounts::default(),
            jacobian_evaluations: 0,
            iterations: 0,
            typical: Vec::new(),
            start: None,
            plateau: false,
        }
    }

    /// One residual evaluation at a point inside the bounds.
    fn eval(&mut self, x: &[f64]) -> Result<Vec<f64>, String> {
        self.counts.function += 1;
        let mut out = vec![0.0; self.m];
        let res = self.problem.eval(x, &mut out).map(|()| out);
        let checked = fd::checked(Some(res), self.m);
        if checked.is_err() {
            self.counts.failed += 1;
        }
        checked
    }

    fn jacobian(&mut self, x: &[f64], r: &[f64], jac: &mut [f64]) -> Result<(), String> {
        self.jacobian_evaluations += 1;
        fd::jacobian(
            self.problem,
            x,
            r,
            self.bounds,
            self.s,
            &self.typical,
            &mut self.counts,
            jac,
        )
    }

    fn is_free(&self, j: usize, xj: f64, gj: f64) -> bool {
        let (l, u) = (self.bounds.lower()[j], self.bounds.upper()[j]);
        !(l == u || (xj <= l && gj > 0.0) || (xj >= u && gj < 0.0))
    }

    fn bound_states(&self, x: &[f64]) -> Vec<BoundState> {
        x.iter()
            .enumerate()
            .map(|(j, &v)| {
                let (l, u) = (self.bounds.lower()[j], self.bounds.upper()[j]);
                if l == u {
                    BoundState::Fixed
                } else if v <= l {
                    BoundState::AtLower
                } else if v >= u {
                    BoundState::AtUpper
                } else {
                    BoundState::Free
                }
            })
            .collect()
    }

    fn solve<O: Observer + ?Sized>(
        &mut self,
        x0: &[f64],
        observer: &mut O,
        scaling: StartScaling,
    ) -> Report {
        let (n, m, s) = (self.n, self.m, self.s);
        let mut x = x0.to_vec();
        self.typical = fd::typical_magnitudes(x0);
        let mut jac = vec![0.0; m * n];
        let mut jac_current = false;
        let restarted = self.start.is_some();
        let start = match self.start.take() {
            Some((r0, j0)) => {
                jac.copy_from_slice(&j0);
                jac_current = true;
                Ok(r0)
            }
            None => self.eval(&x),
        };
        let mut r = match start {
            Ok(r) => r,
            Err(message) => {
                return Report {
                    bound_states: self.bound_states(&x),
                    x,
                    residuals: None,
                    cost: None,
                    residual_norm: None,
                    termination: Termination::InitialEvaluationFailed { message },
                    iterations: 0,
                    jacobian_evaluations: 0,
                    evaluations: self.counts,
                    statistics: Statistics::Unavailable(StatisticsUnavailable::NoResiduals),
                };
            }
        };
        let mut fnorm = enorm(&r);
        if !restarted {
            observer.observe(&IterationRecord {
                iteration: 0,
                x: &x,
                cost: 0.5 * fnorm * fnorm,
                residual_norm: fnorm,
                lm_parameter: 0.0,
                trust_radius: 0.0,
                ratio: 0.0,
                evaluations: self.counts,
            });
        }

        let max_radius_increases = match scaling {
            StartScaling::Nl2sol => MAX_RADIUS_INCREASES_NL2SOL_START,
            StartScaling::ColumnNorms => MAX_RADIUS_INCREASES,
        };
        let mut diag = vec![0.0; n];
        let mut first = true;
        let mut delta = 0.0;
        let mut par = 0.0;
        // The secant S of the augmented model (row-major n × n), the model
        // in use, and what the S update needs from the last accepted step:
        // the step and J_oldᵀ r_new.
        let mut smat = vec![0.0; n * n];
        let mut kind = ModelKind::GaussNewton;
        let mut pending: Option<LastStep> = None;
        // Geodesic acceleration (see `CURVATURE_MAX_RATIO`): the second
        // derivative `r_vv` of the residuals along the last evaluated step
        // `v`, and whether the last iteration met a curved valley.
        let mut curv: Option<Curvature> = None;
        let mut valley = false;

        let termination = 'outer: loop {
            if 0.5 * fnorm * fnorm <= s.absolute_conv_tol {
                break Termination::AbsoluteFunctionConvergence;
            }
            if !jac_current {
                if let Err(message) = self.jacobian(&x, &r, &mut jac) {
                    break Termination::JacobianEvaluationFailed { message };
                }
                jac_current = true;
                if self.start.is_none() && x == x0 {
                    self.start = Some((r.clone(), jac.clone()));
                }
            }
            // Scaling: column norms of J, never decreasing (MINPACK mode 1);
            // NL2SOL's column maxima in its first iteration.
            let nl2sol_first = first && scaling == StartScaling::Nl2sol;
            let rescale = !first && scaling == StartScaling::Nl2sol && self.iterations == 1;
            let ds_old = pending.as_ref().map(|l| scaled_norm(&l.step, &diag));
            for j in 0..n {
                let col = &jac[j * m..(j + 1) * m];
                let cn = if nl2sol_first {
                    col.iter().fold(0.0_f64, |a, v| a.max(v.abs()))
                } else {
                    enorm(col)
                };
                diag[j] = if first || rescale {
                    if cn == 0.0 {
                        1.0
                    } else {
                        cn
                    }
                } else {
                    diag[j].max(cn)
                };
            }
            if rescale {
                if let (Some(old), Some(l)) = (ds_old, pending.as_ref()) {
                    let new = scaled_norm(&l.step, &diag);
                    if old > 0.0 && new > 0.0 {
                        delta *= new / old;
                    }
                }
            }
            let xnorm = scaled_norm(&x, &diag);
            if first {
                // NL2SOL's start lowers this to its own radius below, once
                // the Gauss–Newton step is known.
                delta = s
                    .initial_trust_radius
                    .unwrap_or((INITIAL_RADIUS_FACTOR * xnorm).max(INITIAL_RADIUS_FLOOR));
            }
            let g = jt_mul(&jac, m, n, &r);
            // Secant update of S with the new Jacobian (NL2SOL DG7LIT):
            // y# = g⁺ − J_oldᵀr⁺, weighting vector J⁺ᵀJ⁺s + y#.
            if let Some(last) = pending.take() {
                let step = &last.step;
                // NL2SOL's gradient tests (DG7LIT, TUNER4/TUNER5) after a
                // step whose ratio left MINPACK's radius unchanged: double
                // the radius when the model's gradient at the new point was
                // accurate, or when f still falls steeply along the step
                // (the step stopped short, as along a curved valley).
                if last.gradient_tests {
                    let dinv = |v: &[f64]| -> f64 {
                        let w: Vec<f64> = v.iter().zip(&diag).map(|(a, d)| a / d).collect();
                        enorm(&w)
                    };
                    let err: Vec<f64> = (0..n).map(|j| last.hs[j] + last.g[j] - g[j]).collect();
                    let gts_old: f64 = last.g.iter().zip(step).map(|(a, b)| a * b).sum();
                    let gts_new: f64 = g.iter().zip(step).map(|(a, b)| a * b).sum();
                    if dinv(&err) <= 0.5 * dinv(&last.g) || gts_new < 0.75 * gts_old {
                        let ds: Vec<f64> = step.iter().zip(&diag).map(|(a, d)| a * d).collect();
                        delta = delta.max(2.0 * enorm(&ds));
                    }
                }
                let ysharp: Vec<f64> = g.iter().zip(&last.jtr).map(|(a, b)| a - b).collect();
                let js = j_mul(&jac, m, step);
                let jtjs = jt_mul(&jac, m, n, &js);
                secant_update(&mut smat, n, step, &ysharp, &jtjs);
            }
            // Active set: a parameter on a bound whose gradient component
            // g = Jᵀr points out of the box is held fixed this iteration.
            let free: Vec<usize> = (0..n).filter(|&j| self.is_free(j, x[j], g[j])).collect();
            if free.is_empty() {
                break Termination::RelativeFunctionConvergence;
            }
            let input = ModelInput {
                jac: &jac,
                m,
                n,
                r: &r,
                diag: &diag,
                grad: &g,
                smat: &smat,
            };
            let mut model = Model::new(&input, free, kind);
            // NL2SOL's small first radius, unless the Gauss–Newton step at
            // x₀ lies within MINPACK's cautious one (see `nl2sol_first_radius`).
            if first && scaling == StartScaling::Nl2sol && s.initial_trust_radius.is_none() {
                delta = nl2sol_first_radius(delta, model.newton_norm());
            }

            // Singular convergence: only meaningful when the Gauss–Newton
            // step is longer than the test radius (λ > 0 for it); otherwise
            // the step of that radius *is* the Gauss–Newton step and the
            // relative-function test judges it. The radius is relative to
            // ‖r‖ (scale invariance, see `Settings`). As in NL2SOL, relative
            // function convergence takes precedence.
            if s.singular_conv_tol > 0.0
                && model.gauss_newton_fraction(fnorm) > s.convergence_tolerance
            {
                let mut lambda = 0.0;
                let p = model.step(s.singular_radius * fnorm, &mut lambda);
                if lambda > 0.0 && model.predicted_fraction(&p, fnorm) <= s.singular_conv_tol {
                    break Termination::SingularConvergence;
                }
            }
            if self.iterations >= s.max_iterations {
                break Termination::MaxIterations;
            }

            // Trial steps until one is accepted, assessed as NL2SOL's
            // DA7SST does (Dennis, Gay & Welsch 1981): a trivial decrease
            // shrinks the radius (or first retries with the other model); a
            // poor one is accepted with a smaller radius (or first retried
            // with the other model, keeping it as the fallback); a very good
            // step that is not the model's Newton step is kept and the step
            // recomputed with up to 4× the radius on the same Jacobian, which
            // costs one evaluation where growing the radius by iterations
            // costs a Jacobian each. Fractions are of ‖r‖², so
            // `actual / prered` is NL2SOL's FDIF / PREDUC and `2·dirder` its
            // GTSTEP / F.
            let mut switched = false;
            let mut radinc: i32 = 0;
            let mut saved: Option<Trial> = None;
            let mut rejected = false;
            let accepted: Trial = 'trial: loop {
                // Compute the step; drop from the free set any parameter on
                // a bound that the step would push outward, and recompute.
                let (p, par_used) = loop {
                    let mut par_try = par;
                    let p = model.model_step(delta, &mut par_try);
                    let blocked: Vec<usize> = model
                        .free
                        .iter()
                        .zip(&p)
                        .filter(|&(&j, &pj)| {
                            (x[j] <= self.bounds.lower()[j] && pj < 0.0)
                                || (x[j] >= self.bounds.upper()[j] && pj > 0.0)
                        })
                        .map(|(&j, _)| j)
                        .collect();
                    if blocked.is_empty() {
                        if model.kind() == ModelKind::GaussNewton {
                            par = par_try;
                        }
                        break (p, par_try);
                    }
                    let free: Vec<usize> = model
                        .free
                        .iter()
                        .copied()
                        .filter(|j| !blocked.contains(j))
                        .collect();
                    if free.is_empty() {
                        if let Some(t) = saved.take() {
                            break 'trial t;
                        }
                        break 'outer Termination::RelativeFunctionConvergence;
                    }
                    model = Model::new(&input, free, model.kind());
                };
                // Relative function convergence (NL2SOL DA7SST): the full
                // step of the model in use, on the face the step is taken
                // on, would remove at most `convergence_tolerance` of
                // ‖r‖². As in NL2SOL it is confirmed by the trial step: an
                // accepted step the model predicted well ends the run at the
                // new point, a rejected one at the current point.
                let newton_fraction = model.newton_fraction(fnorm);
                let rfc = newton_fraction.is_some_and(|v| v <= s.convergence_tolerance);
                if p.iter().any(|v| !v.is_finite()) {
                    // Overflow in the step (e.g. Δ underflowed): nothing
                    // sensible can be evaluated.
                    if let Some(t) = saved.take() {
                        break 'trial t;
                    }
                    break 'outer Termination::FalseConvergence;
                }
                // In a curved valley, bend the step along the valley: add
                // the geodesic correction `½ a` (Transtrum & Sethna 2012).
                let mut vel = vec![0.0; n];
                for (&j, &pj) in model.free.iter().zip(&p) {
                    vel[j] = pj;
                }
                let correction = if valley {
                    curv.as_ref()
                        .and_then(|c| c.correction(&model, &vel, &diag, par_used))
                } else {
                    None
                };
                let corrected = correction.is_some();
                let mut pc = p.clone();
                if let Some(c) = &correction {
                    for (a, b) in pc.iter_mut().zip(c) {
                        *a += b;
                    }
                }
                // Project the trial point onto the box.
                let mut trial = x.clone();
                let mut clamped = false;
                for (&j, &pj) in model.free.iter().zip(&pc) {
                    let v = x[j] + pj;
                    let pv = self.bounds.project(j, v);
                    clamped |= pv != v;
                    trial[j] = pv;
                }
                let step: Vec<f64> = trial.iter().zip(&x).map(|(a, b)| a - b).collect();
                let ds: Vec<f64> = step.iter().zip(&diag).map(|(a, d)| a * d).collect();
                let pnorm = enorm(&ds);
                if !(pnorm > 0.0 && pnorm.is_finite()) {
                    if let Some(t) = saved.take() {
                        break 'trial t;
                    }
                    if rfc {
                        break 'outer Termination::RelativeFunctionConvergence;
                    }
                    break 'outer Termination::FalseConvergence;
                }
                if first && radinc == 0 && !switched {
                    delta = delta.min(pnorm);
                }
                // Predicted reductions of the step actually taken
                // (projected), as fractions of ‖r‖²: Gauss–Newton
                // −(2rᵀJs + ‖Js‖²), augmented that minus sᵀSs.
                // A bent step is judged by the model's prediction for its
                // straight part `v`: the linear model cannot see the bend,
                // which only removes the second-order error of `v`.
                let model_step = if corrected && !clamped { &vel } else { &step };
                let js = j_mul(&jac, m, model_step);
                let js_act = if corrected {
                    j_mul(&jac, m, &step)
                } else {
                    js.clone()
                };
                let f2 = fnorm * fnorm;
                let pred_gn = -js
                    .iter()
                    .zip(&r)
                    .map(|(&a, &ri)| a * (2.0 * ri + a))
                    .sum::<f64>()
                    / f2;
                let pred_aug = pred_gn - quad(&smat, n, model_step) / f2;
                let (prered, pred_other) = match model.kind() {
                    ModelKind::GaussNewton => (pred_gn, pred_aug),
                    ModelKind::Augmented => (pred_aug, pred_gn),
                };
                // A longer step that the model says gains little over the
                // kept one is not worth an evaluation (NL2SOL DG7LIT).
                if let Some(t) = &saved {
                    if t.enlarged && prered <= 1.2 * t.actual {
                        break 'trial saved.take().expect("checked");
                    }
                }
                if self.counts.function >= s.max_function_evaluations {
                    if let Some(t) = saved.take() {
                        break 'trial t;
                    }
                    break 'outer Termination::MaxFunctionEvaluations;
                }
                let r1 = match self.eval(&trial) {
                    Ok(r1) => r1,
                    Err(message) => {
                        if let Some(t) = saved.take() {
                            break 'trial t;
                        }
                        // Failed trial: shrink the trust region and retry.
                        delta = FAILURE_SHRINK * delta.min(pnorm);
                        par /= FAILURE_SHRINK;
                        radinc -= 1;
                        if radius_exhausted(reldx(&x, &trial), delta, xnorm, s) {
                            break 'outer Termination::TrialEvaluationsFailed { message };
                        }
                        continue;
                    }
                };
                let fnorm1 = enorm(&r1);
                let actual = 1.0 - (fnorm1 / fnorm) * (fnorm1 / fnorm);
                let actred = if 0.1 * fnorm1 < fnorm { actual } else { -1.0 };
                let dirder = js.iter().zip(&r).map(|(&a, &ri)| a * ri).sum::<f64>() / f2;
                let ratio = if prered > 0.0 { actred / prered } else { 0.0 };
                rejected |= ratio < ACCEPT_RATIO;
                // NL2SOL's model switch: the other model predicted the
                // actual reduction better.
                let other_better = actual.is_finite()
                    && SWITCH_FUZZ * (pred_other - actual).abs() < (prered - actual).abs();
                // A step kept earlier in this iteration wins unless this one
                // is better still.
                if let Some(t) = saved.take() {
                    if fnorm1 >= t.fnorm {
                        break 'trial t;
                    }
                }
                // Fletcher's decrease factor from the quadratic through f,
                // its slope along the step and f(x + s) (NL2SOL's RADFAC
                // with RDFCMN = 0.1; MINPACK's `temp`).
                let shrink = {
                    let mut t = if actred >= 0.0 {
                        0.5
                    } else {
                        0.5 * dirder / (dirder + 0.5 * actred)
                    };
                    if 0.1 * fnorm1 >= fnorm || t.is_nan() || t < 0.1 {
                        t = 0.1;
                    }
                    t.min(0.5)
                };
                let kept = |next_delta: f64, gradient_tests: bool, enlarged: bool| Trial {
                    x: trial.clone(),
                    r: r1.clone(),
                    fnorm: fnorm1,
                    step: step.clone(),
                    js: js.clone(),
                    kind: model.kind(),
                    next_kind: if other_better {
                        model.kind().other()
                    } else {
                        model.kind()
                    },
                    actual,
                    ratio,
                    par_used,
                    clamped,
                    rfc,
                    next_delta,
                    gradient_tests,
                    enlarged,
                };
                if ratio < ACCEPT_RATIO && radinc <= 0 {
                    // No useful decrease: the other model once, else a
                    // smaller radius.
                    if other_better && !switched && !rfc {
                        switched = true;
                        kind = model.kind().other();
                        model = Model::new(&input, model.free.clone(), kind);
                        continue;
                    }
                    if rfc {
                        break 'outer Termination::RelativeFunctionConvergence;
                    }
                    // A straight trial that climbed a valley wall measured
                    // the bend along its own direction: the shorter trials
                    // of this iteration are bent with its `r_ss` (the same
                    // estimate as above, from the nearest trial in that
                    // direction). Survey totals, `tight` / `tight-central` /
                    // `defaults`, none lost either way: MINPACK's start
                    // alone 9,687 / 17,441 / 4,201 → 8,905 / 15,923 /
                    // 3,736 (Bennett5 380 / 352 → 145 / 99, Watson n = 12
                    // 233 → 202); with the NL2SOL start as now 8,777 /
                    // 16,077 / 3,829 → 8,686 / 15,803 / 3,698 (Watson
                    // n = 12 188 → 149; the MGH `tight-central` median
                    // 148 → 127, Dakota's 141).
                    if !corrected && actual.is_finite() {
                        curv = Some(Curvature::new(&r1, &r, &js_act, &step));
                        valley = true;
                    }
                    delta = shrink * pnorm;
                    par /= shrink;
                    radinc -= 1;
                    if radius_exhausted(reldx(&x, &trial), delta, xnorm, s) {
                        break 'outer Termination::FalseConvergence;
                    }
                    continue;
                }
                if ratio <= POOR_RATIO {
                    // A poor decrease: accept it with a smaller radius,
                    // unless the other model would have done better.
                    if other_better && !switched && !rfc {
                        saved = Some(kept(shrink * pnorm, false, false));
                        switched = true;
                        kind = model.kind().other();
                        model = Model::new(&input, model.free.clone(), kind);
                        continue;
                    }
                    par /= shrink;
                    break 'trial kept(shrink * pnorm, false, false);
                }
                // A good decrease. "Very good" is NL2SOL's
                // FDIF ≥ −TUNER3·GTSTEP (TUNER3 = 0.75): the decrease is
                // three quarters of the first-order prediction.
                if actual < -1.5 * dirder || radinc < 0 {
                    break 'trial kept(delta.max(pnorm), true, false);
                }
                // RADFAC = RDFCMX = 4, or at least INCFAC = 2 from the
                // quadratic when the decrease is below 7/8 of first order.
                let radfac = if actual < -1.75 * dirder {
                    (dirder / (2.0 * dirder + actual)).max(2.0)
                } else {
                    4.0
                };
                par *= 0.5;
                let grown = delta.max(radfac * pnorm);
                // Recompute only when the step was shortened by the radius
                // and the Newton step is much longer and promises more.
                let newton_far = match model.newton_norm() {
                    Some(dst0) => {
                        dst0 >= 2.0 * pnorm
                            && newton_fraction.is_some_and(|nred| nred >= 1.2 * actual)
                    }
                    None => true,
                };
                if par_used == 0.0
                    || rfc
                    || clamped
                    || !newton_far
                    || radinc >= max_radius_increases
                {
                    break 'trial kept(grown, false, false);
                }
                // If the longer step does no better, this one is accepted
                // with the radius it was taken with (NL2SOL would keep the
                // larger radius that just failed to improve on it).
                curv = Some(Curvature::new(&r1, &r, &js_act, &step));
                saved = Some(kept(delta.max(pnorm), false, true));
                delta = radfac * pnorm;
                radinc += 1;
            };

            // Accept the step.
            delta = accepted.next_delta;
            let step = accepted.step;
            // A curved valley: a step of this iteration was rejected, yet
            // the one accepted was not poor (NL2SOL's TUNER1). The next
            // iteration starts from the accepted step's `r_vv`. Keeping the
            // bend on for the next iteration also after a bent step with
            // ρ > 0.98 (no rejection) takes Bennett5 to 161 / 126 and the
            // survey total to 8,860 but loses MGH17 start 1 (with ρ > 0.5
            // … 0.99 too; see docs/nist.md); keeping it on after every
            // iteration (NL2SOL's start without the first-radius exception,
            // the bend after a rejected trial, a second attempt after every
            // false convergence) loses nothing but takes Watson n = 12 to
            // 380 evaluations, past twice Dakota's 169.
            valley = rejected && accepted.ratio > POOR_RATIO;
            curv = Some(Curvature::new(
                &accepted.r,
                &r,
                &j_mul(&jac, m, &step),
                &step,
            ));
            let mut hs = jt_mul(&jac, m, n, &accepted.js);
            if accepted.kind == ModelKind::Augmented {
                for (h, v) in hs.iter_mut().zip(sym_mul(&smat, n, &step)) {
                    *h += v;
                }
            }
            let rel = reldx(&x, &accepted.x);
            pending = Some(LastStep {
                jtr: jt_mul(&jac, m, n, &accepted.r),
                g: g.clone(),
                hs,
                gradient_tests: accepted.gradient_tests,
                step,
            });
            x = accepted.x;
            r = accepted.r;
            fnorm = accepted.fnorm;
            jac_current = false;
            self.iterations += 1;
            kind = accepted.next_kind;
            observer.observe(&IterationRecord {
                iteration: self.iterations,
                x: &x,
                cost: 0.5 * fnorm * fnorm,
                residual_norm: fnorm,
                lm_parameter: accepted.par_used,
                trust_radius: delta,
                ratio: accepted.ratio,
                evaluations: self.counts,
            });
            if 0.5 * fnorm * fnorm <= s.absolute_conv_tol {
                break 'outer Termination::AbsoluteFunctionConvergence;
            }
            // NL2SOL skips the convergence tests when the decrease
            // exceeds twice the prediction.
            if accepted.ratio <= 2.0 {
                if accepted.rfc {
                    break 'outer Termination::RelativeFunctionConvergence;
                }
                // X convergence: a full model step (λ = 0, not clamped).
                if accepted.par_used == 0.0 && !accepted.clamped && rel <= s.x_conv_tol {
                    break 'outer Termination::XConvergence;
                }
            }
            first = false;
        };
        // A parameter that no longer moves the residuals (its column of J
        // fell below √ε of its size at x₀): the path ran onto a plateau.
        self.plateau = jac_current
            && self.start.as_ref().is_some_and(|(_, j0)| {
                (0..n).any(|j| {
                    let c = enorm(&jac[j * m..(j + 1) * m]);
                    let c0 = enorm(&j0[j * m..(j + 1) * m]);
                    c <= f64::EPSILON.sqrt() * c0
                })
            });

        let statistics = if !s.compute_statistics {
            Statistics::Unavailable(StatisticsUnavailable::NotRequested)
        } else if let Termination::JacobianEvaluationFailed { message } = &termination {
            Statistics::Unavailable(StatisticsUnavailable::JacobianFailed {
                message: message.clone(),
            })
        } else {
            let ok = if jac_current {
                Ok(())
            } else {
                self.jacobian(&x, &r, &mut jac)
            };
            match ok {
                Ok(()) => statistics_colmajor(&jac, m, n, &r, &x, s.confidence_level),
                Err(message) => {
                    Statistics::Unavailable(StatisticsUnavailable::JacobianFailed { message })
                }
            }
        };

        Report {
            bound_states: self.bound_states(&x),
            cost: Some(0.5 * fnorm * fnorm),
            residual_norm: Some(fnorm),
            residuals: Some(r),
            x,
            termination,
            iterations: self.iterations,
            jacobian_evaluations: self.jacobian_evaluations,
            evaluations: self.counts,
            statistics,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `r(x) = (x₀² − x₁, x₀x₁, x₀ + x₁)` is quadratic, so
    /// `2(r(x + s) − r − Js)` is its exact second derivative along `s`, and
    /// the correction for `v = 2s` is `½·4·a` with `a = −(JᵀJ)⁻¹Jᵀr_ss`.
    #[test]
    fn curvature_correction_of_a_quadratic_residual() {
        let res = |x: &[f64]| vec![x[0] * x[0] - x[1], x[0] * x[1], x[0] + x[1]];
        let x = [0.7, -0.4];
        // Column-major J at x.
        let jac = vec![2.0 * x[0], x[1], 1.0, -1.0, x[0], 1.0];
        let s = [0.05, 0.02];
        let r = res(&x);
        let r1 = res(&[x[0] + s[0], x[1] + s[1]]);
        let js = j_mul(&jac, 3, &s);
        let c = Curvature::new(&r1, &r, &js, &s);
        let exact = [2.0 * s[0] * s[0], 2.0 * s[0] * s[1], 0.0];
        for (a, b) in c.rss.iter().zip(exact) {
            assert!((a - b).abs() <= 1e-15, "{a} vs {b}");
        }
        let diag = [1.0, 1.0];
        let g = jt_mul(&jac, 3, 2, &r);
        let input = ModelInput {
            jac: &jac,
            m: 3,
            n: 2,
            r: &r,
            diag: &diag,
            grad: &g,
            smat: &[0.0; 4],
        };
        let model = Model::new(&input, vec![0, 1], ModelKind::GaussNewton);
        let v = [2.0 * s[0], 2.0 * s[1]];
        let got = c
            .correction(&model, &v, &diag, 0.0)
            .expect("small correction");
        // −(JᵀJ)⁻¹Jᵀr_ss by the normal equations (2 × 2).
        let b = jt_mul(&jac, 3, 2, &c.rss);
        let (a11, a12, a22) = (
            jac[0] * jac[0] + jac[1] * jac[1] + jac[2] * jac[2],
            jac[0] * jac[3] + jac[1] * jac[4] + jac[2] * jac[5],
            jac[3] * jac[3] + jac[4] * jac[4] + jac[5] * jac[5],
        );
        let det = a11 * a22 - a12 * a12;
        let a = [
            -(a22 * b[0] - a12 * b[1]) / det,
            -(a11 * b[1] - a12 * b[0]) / det,
        ];
        for (g, w) in got.iter().zip(a) {
            assert!(
                (g - 2.0 * w).abs() <= 1e-12 * w.abs().max(1e-12),
                "{g} vs {}",
                2.0 * w
            );
        }
        // A step across the measured direction gets no correction.
        assert!(c.correction(&model, &[-s[1], s[0]], &diag, 0.0).is_none());
    }
}
