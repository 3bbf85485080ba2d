//! # optim — bounded Levenberg–Marquardt for nonlinear least squares
//!
//! Minimise `f(x) = ½‖r(x)‖²` subject to `lower ≤ x ≤ upper`, as a drop-in
//! for Dakota's `nl2sol` method (Dakota keyword names and defaults in
//! [`Settings`]). Pure numerics: no I/O; progress goes to an [`Observer`].
//!
//! ```
//! use mlsm::optim::{Bounds, EvalFailure, Residuals, Settings, minimize};
//! struct Line;
//! impl Residuals for Line {
//!     fn n_params(&self) -> usize { 2 }
//!     fn n_residuals(&self) -> usize { 4 }
//!     fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
//!         for (i, (o, y)) in out.iter_mut().zip([1.1, 2.9, 5.2, 6.8]).enumerate() {
//!             *o = x[0] + x[1] * i as f64 - y;
//!         }
//!         Ok(())
//!     }
//! }
//! let bounds = Bounds::new(vec![f64::NEG_INFINITY, f64::NEG_INFINITY], vec![10.0, 1.5]).unwrap();
//! let report = minimize(&Line, &[0.0, 0.0], &bounds, &Settings::default()).unwrap();
//! // b on its upper bound, a = mean(y − 1.5 t) = 1.75: what Dakota's NL2SOL
//! // printed for this deck (docs/dakota-protocol.md §4, k02).
//! assert_eq!(report.x[1], 1.5);
//! assert!((report.x[0] - 1.75).abs() < 1e-9);
//! assert!(report.termination.is_converged());
//! ```
//!
//! ## Method
//!
//! **Trust-region Levenberg–Marquardt** (Moré 1978, "The Levenberg–Marquardt
//! algorithm: implementation and theory", as in MINPACK `lmder`):
//! at `x` with Jacobian `J` the step solves
//! `min ‖r + J p‖²` subject to `‖D p‖ ≤ Δ`, i.e.
//! `(JᵀJ + λDᵀD) p = −Jᵀr` with `λ ≥ 0` chosen by Moré's safeguarded Newton
//! iteration so that `‖D p‖ ≈ Δ` (or `λ = 0` when the Gauss–Newton step fits),
//! computed from a column-pivoted QR of `J` and Givens rotations (no normal
//! equations). `D = diag(d_j)` with `d_j` the largest column norm `‖J_j‖` seen
//! so far (MINPACK mode 1).
//!
//! **Step assessment and radius: NL2SOL's** (`DA7SST`/`DG7LIT`; tuning
//! constants `TUNER1` = 0.1, `TUNER2` = 10⁻⁴, `TUNER3` = 0.75, `RDFCMN` = 0.1,
//! `RDFCMX` = 4, `INCFAC` = 2). With `ρ` = actual / predicted reduction:
//! `ρ < 10⁻⁴` rejects the step (retried once with the other model when that
//! one would have predicted the outcome, else with `Δ = γ‖Ds‖`, `γ ∈ [0.1,
//! ½]` from Fletcher's quadratic through `f`, its slope and `f(x+s)`);
//! `ρ ≤ 0.1` accepts it with `Δ = γ‖Ds‖` (after one retry with the other
//! model, kept as the fallback); a *very good* step, whose decrease is at
//! least ¾ of the first-order prediction `−gᵀs`, raises the radius to
//! `max(Δ, 4‖Ds‖)` (2 to 4 by the same quadratic when the decrease is below
//! ⅞ of it) and, when it was cut short by the radius while the Newton step of
//! the model is at least twice as long and promises ≥ 1.2× the decrease
//! obtained, is *recomputed with the larger radius on the same Jacobian*:
//! one evaluation where growing the radius iteration by iteration costs a
//! Jacobian each. If the longer step does no better the shorter one is
//! accepted, with its own radius (NL2SOL keeps the larger one), and at most
//! two such increases are made per iteration (NL2SOL has no limit: see
//! `MAX_RADIUS_INCREASES` for BoxBOD). Any other accepted step keeps `Δ`
//! (never shrinking it below `‖Ds‖`), after which NL2SOL's *gradient tests*
//! (`TUNER4`/`TUNER5`) run at the next point and double the radius when the
//! model's gradient there was accurate (`‖D⁻¹(g₀ + H s − g)‖ ≤ ½‖D⁻¹g₀‖`) or
//! `f` still falls steeply along the step (`gᵀs < ¾ g₀ᵀs`).
//!
//! **The first iteration: NL2SOL's, with a second attempt** (unless
//! [`Settings::initial_trust_radius`] is given). The run starts as NL2SOL
//! does: `D` the column maxima `max_k |J_kj|` (`DD7UPD`) and the absolute
//! radius `LMAX0/1.1` = 1/1.1, growing up to eight times fourfold within the
//! iteration; from the second iteration on, `D` is the column norms (`Δ`
//! carried over in proportion to `‖D s‖`). One exception: when the
//! Gauss–Newton step at `x₀` lies within MINPACK's cautious radius
//! `max(0.1‖D x₀‖, 0.3)`, it is taken (no growth from 1/1.1 needed). If that
//! attempt ends in singular convergence, or in false convergence on a
//! plateau (a column of `J` fell below √ε of its size at `x₀`), a second one starts again
//! from `x₀` the MINPACK way (`D` the column norms, never decreasing,
//! `Δ₀ = max(0.1‖D x₀‖, 0.3)`, at most two radius increases per iteration),
//! reusing `r(x₀)` and `J(x₀)`; the evaluations of both count and the lower
//! end point is reported. NL2SOL's small first steps keep Bennett5 out of a
//! long curved valley that MINPACK's lead into (34 / 27 evaluations against
//! 380 / 352; Dakota 38 / 26); the second attempt rescues NIST MGH10 start 1
//! (singular convergence at `b₂ ≈ −3.3e6`) and BoxBOD start 1 (false
//! convergence where `J` vanishes), which the NL2SOL start sends astray.
//!
//! **Curved valleys: a geodesic correction** (Transtrum & Sethna 2012,
//! arXiv:1201.5885; not in NL2SOL). Where the path meets a narrow curved
//! valley far from the solution (NIST Bennett5, Lanczos1–3 and MGH17 from
//! start 1), the straight step is limited by the valley's bend, not by the
//! model: a step of radius `Δ` gains as predicted (`ρ ≈ 0.93`), one of `4Δ`
//! climbs the valley wall (`ρ < 0`), and NL2SOL's rules, like MINPACK's,
//! then advance about 1 % of `f` per Jacobian. NL2SOL's own remedies do not
//! reach this: its augmented model `S` holds `Σ rᵢ∇²rᵢ`, which is negligible
//! for these small residuals. Its scale and first radius change the path,
//! not the crawl (survey of `tests/survey.rs`, tight): `D` decaying by
//! NL2SOL's `DFAC` = 0.6 left Bennett5 at 1,089 / 1,500 evaluations and lost
//! MGH17 start 1; NL2SOL's column maxima (`DD7UPD`) with its absolute first
//! radius `LMAX0/1.1` avoided Bennett5's valley (31 / 27, as Dakota) but
//! left Lanczos1–3 start 1 at 1,248–1,517 and lost MGH10 start 1, MGH17
//! start 1 and the trigonometric function. So after an iteration
//! in which a step was rejected and the accepted one was not poor
//! (`ρ > 0.1`), each step `v` is bent along the valley by `½a`,
//! `a = −(JᵀJ + λDᵀD)⁻¹Jᵀr_vv`, with `r_vv` taken without an evaluation from
//! the last evaluated trial `s`: `r(x + s) = r + Js + ½r_ss + O(‖s‖³)`, and
//! `r_vv ≈ (‖Dv‖/‖Ds‖)² r_ss` when `v` points within cosine 0.9 of `s`. The
//! correction is used only while `2‖D·½a‖ ≤ 0.75‖Dv‖` (Transtrum's α), and
//! the step is judged by the model's prediction for its straight part `v`
//! (the bend only removes `v`'s second-order error, which the linear model
//! cannot see). Applying it in every iteration instead lost MGH17 start 1
//! (to the singular point f = 1.10604 where Dakota stops too). Within an
//! iteration, a straight trial that is rejected has measured the bend along
//! its own direction, so the shorter trials after it are bent with its
//! `r_ss` (Watson n = 12: 188 → 149 evaluations, the MGH `tight-central`
//! median 148 → 127; Bennett5 with MINPACK's start alone 380 / 352 → 145 /
//! 99).
//!
//! **Two models, NL2SOL's adaptive switching** (Dennis, Gay & Welsch 1981,
//! "An adaptive nonlinear least-squares algorithm", ACM TOMS 7). Besides the
//! Gauss–Newton model `½‖r + J s‖²` the solver keeps the augmented model
//! `½‖r‖² + gᵀs + ½ sᵀ(JᵀJ + S)s`, where `S ≈ Σ rᵢ∇²rᵢ` is the structured
//! secant update of NL2SOL (`DS7LUP`, with `DG7LIT`'s sizing factor
//! `min(1, |sᵀy#|/|sᵀSs|)` and Fletcher & Al-Baali's weighting vector
//! `JᵀJ s + y#`), so that `S⁺ s = y# = (J⁺ − J)ᵀ r⁺`; `S₀ = 0` and the first
//! model is Gauss–Newton. The augmented step is the exact trust-region step
//! (Moré & Sorensen 1983) of the scaled `n × n` model
//! `D⁻¹(JᵀJ + S)D⁻¹`, solved from its eigendecomposition (`n` is the number
//! of free parameters, a handful), indefinite and hard cases included; the
//! Gauss–Newton step stays Moré's QR-based LM step. After every trial step
//! both models' predicted reductions are compared with the actual one, and
//! the model whose error is smaller by NL2SOL's `FUZZ` = 1.5 is used next;
//! a rejected step is retried once from the same point and radius with the
//! other model when that one would have predicted it. On small-residual
//! problems `S` stays small and the iteration is Moré's LM; on
//! large-residual ones (NIST ENSO, MGH Brown–Dennis) the augmented model
//! restores superlinear convergence where Gauss–Newton converges linearly.
//!
//! **Bounds: projection with an active set** (a projected Levenberg–Marquardt
//! method in the sense of Kanzow, Yamashita & Fukushima 2004, with an
//! active-set rule in the spirit of Bertsekas 1982 for simple bounds). At each iteration a
//! parameter on a bound is held fixed when the gradient `g = Jᵀr` points out
//! of the box (`x_j = l_j, g_j > 0` or `x_j = u_j, g_j < 0`); the LM step is
//! computed in the remaining (free) parameters; a free parameter on a bound
//! that the step would push outward is also fixed and the step recomputed;
//! finally the trial point is projected onto the box, and the ratio test uses
//! the predicted reduction of the *projected* step. Why this and not
//! Coleman–Li reflective scaling (scipy `trf`): it keeps Moré's subproblem and
//! its `λ` iteration exactly (the brief's core), the active parameters sit
//! *exactly* on their bounds (so an optimum on a bound is found to full
//! precision, not approached at a rate set by the affine scaling), and the
//! free-set model gives NL2SOL's convergence tests a clean meaning on the face
//! of the box. **No evaluation outside the bounds is ever requested**: trial
//! points are projected and finite-difference steps turn inward at a bound
//! (the rules of the private `fd` module, as observed for Dakota in
//! docs/dakota-protocol.md §4: forward `x + h` unless that passes the upper bound, then
//! `x − h`; central falls back to one-sided at a bound).
//!
//! **Convergence tests** (NL2SOL `DA7SST`, Dennis, Gay & Welsch 1981), on
//! the free-set model:
//! * absolute: `½‖r‖² ≤ absolute_conv_tol`;
//! * relative function: the full step of the model in use would remove at
//!   most `convergence_tolerance·½‖r‖²` (NL2SOL's `NREDUC ≤ RFCTOL·|F|`; for
//!   the augmented model only when it is positive definite, as in NL2SOL).
//!   As in NL2SOL the test is confirmed by the trial step taken from that
//!   point: accepted with at most twice the predicted decrease, the run
//!   ends at the new point; rejected, at the current point;
//! * singular: the Gauss–Newton step is longer than `singular_radius·‖r‖`
//!   (scaled norm) and the step of that length is predicted to remove at
//!   most `singular_conv_tol·½‖r‖²` (not tested when the relative-function
//!   test holds, which takes precedence as in NL2SOL);
//! * x: an accepted full model step (`λ = 0`, not clamped) changed every
//!   parameter by at most `x_conv_tol` relative to itself
//!   (`|Δx_j| ≤ tol·(|x_j| + |x⁺_j|)`; NL2SOL's `RELDX` scales by the
//!   largest component instead, which let small parameters stop in their
//!   third digit) and the decrease was at most twice the prediction;
//! * false: a rejected step had relative size `≤ false_conv_tol` (same
//!   measure).
//!
//! Limits: `max_iterations` (accepted steps), `max_function_evaluations`
//! (the solver's own evaluations; FD evaluations are not counted, as in
//! NL2SOL).
//!
//! **Evaluation failures** (an `Err` or any non-finite residual): at the
//! initial point the solve ends with
//! [`Termination::InitialEvaluationFailed`]. At a trial point the trust radius
//! is cut to `¼ min(Δ, ‖Ds‖)` and the step recomputed; when that shrinks the
//! step below `false_conv_tol` the solve ends with
//! [`Termination::TrialEvaluationsFailed`]. A finite-difference point that
//! fails is retried once in the opposite direction.
//!
//! **Statistics** at the solution follow Dakota's confidence intervals
//! (`LeastSq::get_confidence_intervals`, see [`RegressionStatistics`]):
//! `s² (JᵀJ)⁻¹` with `s² = ‖r‖²/(m − n)`, standard errors, and
//! `x ± t_{0.975, m−n}·se` with a Student-t quantile computed here
//! ([`student_t_quantile`]).
//!
//! **Determinism**: all arithmetic is sequential; parallelism is only across
//! independent evaluations in [`Residuals::eval_batch`], each writing its own
//! slot, so results are bit-identical for any thread count.
//!
//! ## Verification (`optim::tests`, `cargo test --release --lib optim:: -- --nocapture`)
//!
//! * NIST StRD, 27 problems × 2 starts, LRE ≥ 4 in every parameter: 54/54
//!   with forward differences (step 1e-7) and `convergence_tolerance` 1e-10
//!   (median 55.5 evaluations incl. FD), 54/54 with central differences at
//!   1e-10 (median 102) and 1e-12 (median 103); Dakota NL2SOL: 49/54.
//!   With the parameters rounded to 16 digits, as the decks' parameters file
//!   carries them, also 54/54 forward and central (medians 54 and 93.5).
//!   MGH17 start 1 is chaotic in its first steps (a 1e-16 perturbation
//!   changes its path); it needs 625 evaluations, both attempts counted
//!   (4,203 before the geodesic correction). Lanczos1–3 from start 1 take
//!   319, 336 and 342 (Dakota 453, 359, 304), Bennett5 34 and 27 (Dakota
//!   38 and 26), Watson n = 12 149 (Dakota 169).
//! * Moré–Garbow–Hillstrom, 35 functions: all 35 reach a minimum listed in
//!   the paper (central or forward differences); without the floor of `Δ₀`
//!   the trigonometric function ended in its local minimum 2.79506e-5.
//! * Bounds: optima on a bound exactly (LRE 15) with the free parameters to
//!   LRE ≥ 6 against closed forms or an independent golden-section search;
//!   Gay's bounded MGH variants; a recording wrapper shows no request outside
//!   the box, FD points included.
//! * Statistics: OLS covariance of a straight line exactly (analytic J) and
//!   to 1e-9 (FD); NIST certified standard deviations to LRE ≥ 4; Student-t
//!   quantiles against closed forms and tables to 1e-12.

mod bounds;
mod error;
mod fd;
mod lm;
mod problem;
mod qr;
mod report;
mod secant;
mod settings;
mod stats;

#[cfg(test)]
mod tests;

pub use bounds::Bounds;
pub use error::OptimError;
pub use lm::{minimize, Solver};
pub use problem::{EvalFailure, Residuals};
pub use report::{
    BoundState, EvaluationCounts, IterationRecord, NoObserver, Observer, Report, Termination,
};
pub use settings::{JacobianMethod, Settings};
pub use stats::{
    regression_statistics, student_t_cdf, student_t_quantile, RegressionStatistics, Statistics,
    StatisticsUnavailable,
};
