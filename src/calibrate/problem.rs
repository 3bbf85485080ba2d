//! The calibration as an [`optim::Residuals`](crate::optim::Residuals) problem whose evaluations
//! run the analysis driver through an [`Evaluator`], with Dakota's evaluation bookkeeping:
//! evaluation ids, the evaluation cache, and `failure_capture`. Pure logic; the evaluator does
//! the I/O.
//!
//! Rules followed (docs/dakota-protocol.md §1, §3.4 and `docs/dakota-protocol.md §3.5):
//! * **eval ids** count from 1 in request order; a finite-difference batch gets consecutive ids
//!   in column order; a repeated point (exact same variables) is not re-run ("Duplication
//!   detected", p01, p09) but still consumes an id, as in Dakota's
//!   `13 total (11 new, 2 duplicate)`; `deactivate evaluation_cache` turns the cache off;
//! * **failure** is the driver's `FAIL` (or `{"fail": true}`); what happens is the deck's
//!   `failure_capture`:
//!   - `abort` (default): the study stops, `Failure captured: aborting due to failure in
//!     evaluation N...` (f01, n04);
//!   - `retry K`: the same eval id is re-run up to K times, `Failure captured: retry attempt
//!     k/K for evaluation N.`; then `Retry limit exceeded for evaluation N.  Aborting...`
//!     (f02, f03);
//!   - `recover v…`: the values become `v`, `Failure captured: recovering with specified
//!     function values for evaluation N.` (f04);
//!   - `continuation`: the same eval id is re-run at points halfway back toward the last
//!     successful point, advancing again after each success; after 10 halvings `Interval
//!     halving limit exceeded in continuation for evaluation N: aborting...` (f05, n03);
//! * a driver that cannot be run, writes no results file or an unreadable one **aborts
//!   whatever `failure_capture` says** (f12, f13, f28, f29); one killed by a signal is a
//!   failure (the runner's departure from Dakota, docs/dakota-protocol.md §8);
//! * with a restart journal, every completed evaluation is appended (and flushed) before it
//!   counts, and `--read-restart` evaluations are served instead of run (§7).
//! * the exit status of the driver is ignored (f10, f11).
//!
//! An abort cannot be expressed through the solver's interface, so from then on every
//! evaluation returns a failure without running anything; the solver stops within a few
//! cheap iterations and [`Problem::finish`] reports the abort.

use std::collections::BTreeMap;
use std::sync::Mutex;

use crate::dakota::deck::FailureCapture;
use crate::dakota::params::{DerivativeVariable, Evaluation, FunctionRequest, ParamsFormat};
use crate::dakota::params::{VarValue, Variable};
use crate::dakota::results::{read_results, ResultsFormat, ResultsOutcome};
use crate::optim::{EvalFailure, Residuals};

use super::restart::{point_key, record_line, Record, Served};
use super::setup::Calibration;

/// Where completed evaluations are journaled (`runner::RestartWriter` appends and flushes
/// each line to the restart file before returning).
pub trait RestartSink: Sync {
    /// Append one journal line; an error aborts the study.
    fn append(&self, line: &str) -> Result<(), String>;
}

/// Maximum number of interval halvings in `failure_capture continuation` (Dakota: 10, f05).
pub const MAX_CONTINUATION_CUTS: usize = 10;

/// One run of the analysis driver: the evaluation as it goes into the parameters file.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Dakota's evaluation id (1, 2, …).
    pub eval_id: usize,
    /// Variables, ASV (1 for every function), DVV (all variables), no analysis components,
    /// no metadata.
    pub evaluation: Evaluation,
}

/// What one driver run gave.
#[derive(Debug, Clone, PartialEq)]
pub enum DriverOutcome {
    /// The function values, one per calibration term (may be NaN or ±inf: Dakota accepts them
    /// in standard results files; the solver treats a non-finite residual as a failed
    /// evaluation, as NL2SOL does).
    Values(Vec<f64>),
    /// The driver signalled failure (`FAIL`…, `{"fail": true}`).
    Fail,
    /// The study must abort (the message is Dakota's).
    Abort(String),
}

/// Runs the analysis driver. Implementations do the I/O (processes, files) or evaluate
/// in-process; they must return one outcome per request, in request order, and must not let
/// the order in which concurrent runs finish affect anything.
pub trait Evaluator: Sync {
    /// Run the driver for each request.
    fn run(&self, requests: &[Request]) -> Vec<DriverOutcome>;
}

/// Read a results file's text by Dakota 6.24's rules (`dakota::results::read_results`) into an
/// outcome; `name` is the results file name for the message.
pub fn interpret_results(
    text: &str,
    request: &Request,
    format: ResultsFormat,
    name: &str,
) -> DriverOutcome {
    let e = &request.evaluation;
    match read_results(text, &e.functions, &e.metadata, e.n_dvv(), format) {
        Ok(ResultsOutcome::Fail) => DriverOutcome::Fail,
        Ok(ResultsOutcome::Values(r)) => DriverOutcome::Values(
            r.functions
                .iter()
                .map(|f| f.value.unwrap_or(f64::NAN))
                .collect(),
        ),
        Err(err) => DriverOutcome::Abort(format!(
            "Error(s) encountered reading results file {name} for Evaluation {}: {err}",
            request.eval_id
        )),
    }
}

/// Something that happened to one evaluation, for progress reporting.
#[derive(Debug, Clone, PartialEq)]
pub enum EvalEvent {
    /// A point was evaluated (or found in the cache).
    Evaluated {
        /// Evaluation id.
        eval_id: usize,
        /// Whether the cache answered (no driver run).
        duplicate: bool,
        /// Whether the final outcome was a failure (non-finite values included).
        failed: bool,
    },
    /// A failure was captured; the message is Dakota's (`Failure captured: …`).
    FailureCaptured {
        /// Evaluation id.
        eval_id: usize,
        /// Dakota's message.
        message: String,
    },
}

/// Evaluation counts in Dakota's terms (`Function evaluation summary: T total (N new, D
/// duplicate)`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct RunCounts {
    /// Evaluation ids handed out.
    pub total: usize,
    /// Evaluations that ran the driver.
    pub new: usize,
    /// Evaluations answered by the cache.
    pub duplicate: usize,
    /// Driver runs, including retries and continuation points.
    pub driver_runs: usize,
    /// Evaluations that failed (after failure capture), including non-finite values.
    pub failed: usize,
    /// Evaluations served from the restart journal (`--read-restart`) instead of running the
    /// driver (counted in `new` too).
    pub restarted: usize,
}

/// One solver-level evaluation (the initial point and trial points; finite-difference points
/// are not included, as in Dakota's tabular file).
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryEntry {
    /// Evaluation id.
    pub eval_id: usize,
    /// The variables.
    pub x: Vec<f64>,
    /// The driver's function values (after `recover`), if the evaluation succeeded.
    pub responses: Option<Vec<f64>>,
    /// The residuals the solver saw, if the evaluation succeeded.
    pub residuals: Option<Vec<f64>>,
}

/// Why the study stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Abort {
    /// Evaluation id.
    pub eval_id: usize,
    /// `analysis_drivers` (the driver could not be run or read) or `failure_capture`.
    pub keyword: &'static str,
    /// Dakota's message.
    pub message: String,
}

/// What the problem recorded during a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemLog {
    /// Counts.
    pub counts: RunCounts,
    /// Solver-level evaluations in order.
    pub history: Vec<HistoryEntry>,
    /// Set when the study was aborted.
    pub abort: Option<Abort>,
    seen: BTreeMap<Vec<u64>, (usize, Vec<f64>)>,
}

impl ProblemLog {
    /// The evaluation id and driver responses of the first successful evaluation at exactly `x`.
    pub fn lookup(&self, x: &[f64]) -> Option<(usize, &[f64])> {
        self.seen
            .get(&key(x))
            .map(|(id, raw)| (*id, raw.as_slice()))
    }
}

struct State {
    next_id: usize,
    counts: RunCounts,
    history: Vec<HistoryEntry>,
    seen: BTreeMap<Vec<u64>, (usize, Vec<f64>)>,
    last_good: Option<Vec<f64>>,
    abort: Option<Abort>,
}

fn key(x: &[f64]) -> Vec<u64> {
    point_key(x)
}

/// The restart side of a [`Problem`]: journaled points to serve, and where to journal.
#[derive(Clone, Copy, Default)]
pub struct Restart<'a> {
    /// Evaluations read from `--read-restart`.
    pub served: Option<&'a Served>,
    /// The journal being written.
    pub sink: Option<&'a dyn RestartSink>,
    /// Whether served evaluations are journaled again (false when reading and writing the same
    /// file, which holds them already).
    pub rejournal_served: bool,
}

/// The calibration problem: implements [`Residuals`] by running the driver.
pub struct Problem<'a, E: Evaluator + ?Sized> {
    cal: &'a Calibration,
    evaluator: &'a E,
    capture: FailureCapture,
    cache: bool,
    on_event: &'a (dyn Fn(&EvalEvent) + Sync),
    restart: Restart<'a>,
    state: Mutex<State>,
}

impl<'a, E: Evaluator + ?Sized> Problem<'a, E> {
    /// A problem running `evaluator`; `capture` is the deck's `failure_capture`, `cache` false
    /// for `deactivate evaluation_cache`; `on_event` receives progress.
    pub fn new(
        cal: &'a Calibration,
        evaluator: &'a E,
        capture: FailureCapture,
        cache: bool,
        on_event: &'a (dyn Fn(&EvalEvent) + Sync),
    ) -> Self {
        Problem {
            cal,
            evaluator,
            capture,
            cache,
            on_event,
            restart: Restart::default(),
            state: Mutex::new(State {
                next_id: 1,
                counts: RunCounts::default(),
                history: Vec::new(),
                seen: BTreeMap::new(),
                last_good: None,
                abort: None,
            }),
        }
    }

    /// The evaluation written to the parameters file for `x` (docs/dakota-protocol.md §2.1: ASV 1 for every
    /// function with NL2SOL and Dakota finite differences, DVV = all continuous variables,
    /// `0 analysis_components`, `0 metadata`).
    pub fn evaluation(&self, eval_id: usize, x: &[f64]) -> Evaluation {
        build_evaluation(self.cal, eval_id, x)
    }

    /// The problem of `deck` (its `failure_capture` and evaluation cache), serving and
    /// journaling as `restart` says.
    pub fn for_deck(
        cal: &'a Calibration,
        deck: &crate::dakota::deck::CalibrationDeck,
        evaluator: &'a E,
        on_event: &'a (dyn Fn(&EvalEvent) + Sync),
        restart: Restart<'a>,
    ) -> Self {
        Problem::new(
            cal,
            evaluator,
            deck.interface.failure_capture.clone(),
            !deck.interface.deactivate.evaluation_cache,
            on_event,
        )
        .with_restart(restart)
    }

    /// Serve and journal evaluations as `restart` says.
    pub fn with_restart(self, restart: Restart<'a>) -> Self {
        Problem { restart, ..self }
    }

    /// Journal one completed evaluation; a write failure aborts the study.
    fn journal(&self, st: &mut State, eval_id: usize, x: &[f64], values: Option<&[f64]>) {
        let Some(sink) = self.restart.sink else {
            return;
        };
        let rec = Record {
            eval_id,
            x: x.to_vec(),
            asv: vec![1; self.cal.n_functions()],
            values: values.map(<[f64]>::to_vec),
        };
        if let Err(m) = sink.append(&record_line(&rec)) {
            let m = format!("cannot append evaluation {eval_id} to the restart journal: {m}");
            self.abort(st, eval_id, "restart", m);
        }
    }

    /// Evaluate `xs` as solver-level evaluations (recorded in the history and the tabular
    /// file), in order; a parameter study's points.
    pub fn evaluate_points(&self, xs: &[Vec<f64>]) -> Vec<Result<Vec<f64>, EvalFailure>> {
        let refs: Vec<&[f64]> = xs.iter().map(Vec::as_slice).collect();
        self.evaluate(&refs, true)
    }

    /// The abort, if the study was aborted.
    pub fn aborted(&self) -> Option<Abort> {
        self.lock().abort.clone()
    }

    /// The log, once the solver has returned.
    pub fn finish(self) -> ProblemLog {
        let st = self
            .state
            .into_inner()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        ProblemLog {
            counts: st.counts,
            history: st.history,
            abort: st.abort,
            seen: st.seen,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn run_one(&self, st: &mut State, eval_id: usize, x: &[f64]) -> DriverOutcome {
        st.counts.driver_runs += 1;
        let req = Request {
            eval_id,
            evaluation: self.evaluation(eval_id, x),
        };
        self.evaluator
            .run(std::slice::from_ref(&req))
            .into_iter()
            .next()
            .unwrap_or_else(|| DriverOutcome::Abort("the evaluator returned no outcome".into()))
    }

    fn abort(&self, st: &mut State, eval_id: usize, keyword: &'static str, message: String) {
        if st.abort.is_none() {
            st.abort = Some(Abort {
                eval_id,
                keyword,
                message,
            });
        }
    }

    fn captured(&self, eval_id: usize, message: String) {
        (self.on_event)(&EvalEvent::FailureCaptured { eval_id, message });
    }

    /// Apply `failure_capture` to a first outcome; `None` after an abort.
    fn resolve(
        &self,
        st: &mut State,
        eval_id: usize,
        x: &[f64],
        first: DriverOutcome,
    ) -> Option<Vec<f64>> {
        let outcome = match first {
            DriverOutcome::Fail => match &self.capture {
                FailureCapture::Abort => {
                    let m = format!(
                        "Failure captured: aborting due to failure in evaluation {eval_id}..."
                    );
                    self.abort(st, eval_id, "failure_capture", m);
                    return None;
                }
                FailureCapture::Retry(limit) => {
                    let mut out = DriverOutcome::Fail;
                    for k in 1..=*limit {
                        self.captured(
                            eval_id,
                            format!(
                                "Failure captured: retry attempt {k}/{limit} for evaluation {eval_id}."
                            ),
                        );
                        out = self.run_one(st, eval_id, x);
                        if !matches!(out, DriverOutcome::Fail) {
                            break;
                        }
                    }
                    if matches!(out, DriverOutcome::Fail) {
                        let m =
                            format!("Retry limit exceeded for evaluation {eval_id}.  Aborting...");
                        self.abort(st, eval_id, "failure_capture", m);
                        return None;
                    }
                    out
                }
                FailureCapture::Recover(values) => {
                    if values.len() != self.cal.n_functions() {
                        let m = "Error: length of recovery function values specification must \
                                 equal the total number of functions."
                            .to_string();
                        self.abort(st, eval_id, "failure_capture", m);
                        return None;
                    }
                    self.captured(
                        eval_id,
                        format!(
                            "Failure captured: recovering with specified function values for \
                             evaluation {eval_id}."
                        ),
                    );
                    DriverOutcome::Values(values.clone())
                }
                FailureCapture::Continuation => self.continuation(st, eval_id, x)?,
            },
            other => other,
        };
        match outcome {
            DriverOutcome::Values(v) => Some(v),
            DriverOutcome::Abort(m) => {
                self.abort(st, eval_id, "analysis_drivers", m);
                None
            }
            // A retry that ended in FAIL was handled above; a continuation never returns Fail.
            DriverOutcome::Fail => {
                let m =
                    format!("Failure captured: aborting due to failure in evaluation {eval_id}...");
                self.abort(st, eval_id, "failure_capture", m);
                None
            }
        }
    }

    /// Dakota's continuation: from the last good point `s` toward the target `t`, evaluate at
    /// `s + ρ(t − s)`; on failure `ρ ← (ρ_good + ρ)/2` (one cut), on success `ρ_good ← ρ` and
    /// try `ρ = 1` again; more than [`MAX_CONTINUATION_CUTS`] cuts abort.
    fn continuation(&self, st: &mut State, eval_id: usize, t: &[f64]) -> Option<DriverOutcome> {
        let halving_limit = || {
            format!(
                "Interval halving limit exceeded in continuation for evaluation {eval_id}: \
                 aborting..."
            )
        };
        let Some(s) = st.last_good.clone() else {
            let m = format!(
                "Failure captured in evaluation {eval_id} before any successful evaluation: \
                 continuation has no point to step back to; aborting..."
            );
            self.abort(st, eval_id, "failure_capture", m);
            return None;
        };
        self.captured(
            eval_id,
            format!("Failure captured: halving interval toward evaluation {eval_id}'s point."),
        );
        let (mut good, mut rho) = (0.0_f64, 1.0_f64);
        let mut cuts = 0usize;
        loop {
            // The point at rho failed (rho = 1: the target itself).
            cuts += 1;
            if cuts > MAX_CONTINUATION_CUTS {
                self.abort(st, eval_id, "failure_capture", halving_limit());
                return None;
            }
            rho = 0.5 * (good + rho);
            loop {
                let p: Vec<f64> = s
                    .iter()
                    .zip(t)
                    .map(|(&a, &b)| if rho == 1.0 { b } else { a + rho * (b - a) })
                    .collect();
                match self.run_one(st, eval_id, &p) {
                    DriverOutcome::Values(v) if rho == 1.0 => {
                        return Some(DriverOutcome::Values(v));
                    }
                    DriverOutcome::Values(_) => {
                        good = rho;
                        rho = 1.0;
                    }
                    DriverOutcome::Fail => break,
                    abort @ DriverOutcome::Abort(_) => return Some(abort),
                }
            }
        }
    }

    /// Evaluate points; `record` marks solver-level evaluations (history, tabular file).
    fn evaluate(&self, xs: &[&[f64]], record: bool) -> Vec<Result<Vec<f64>, EvalFailure>> {
        let mut st = self.lock();
        let aborted = || Err(EvalFailure::new("the study was aborted"));
        if st.abort.is_some() {
            return xs.iter().map(|_| aborted()).collect();
        }
        enum Slot {
            Cached(usize, Vec<f64>),
            /// The same point as an earlier request of this call (Dakota finds duplicates
            /// among queued evaluations too).
            Pending(usize),
            Served(usize, Option<Vec<f64>>),
            Run(usize),
        }
        let mut slots = Vec::with_capacity(xs.len());
        let mut requests = Vec::new();
        let mut queued: BTreeMap<Vec<u64>, ()> = BTreeMap::new();
        for x in xs {
            let id = st.next_id;
            st.next_id += 1;
            st.counts.total += 1;
            let hit = if self.cache {
                st.seen.get(&key(x)).map(|(_, raw)| raw.clone())
            } else {
                None
            };
            let asv = vec![1u8; self.cal.n_functions()];
            let served = match (&hit, self.restart.served) {
                (None, Some(s)) => s.get(x, &asv),
                _ => None,
            };
            if hit.is_none() && self.cache && queued.contains_key(&key(x)) {
                st.counts.duplicate += 1;
                slots.push(Slot::Pending(id));
                continue;
            }
            queued.insert(key(x), ());
            match (hit, served) {
                (Some(raw), _) => {
                    st.counts.duplicate += 1;
                    slots.push(Slot::Cached(id, raw));
                }
                (None, Some(outcome)) => {
                    st.counts.new += 1;
                    st.counts.restarted += 1;
                    slots.push(Slot::Served(id, outcome));
                }
                (None, None) => {
                    slots.push(Slot::Run(requests.len()));
                    requests.push(Request {
                        eval_id: id,
                        evaluation: self.evaluation(id, x),
                    });
                }
            }
        }
        st.counts.new += requests.len();
        st.counts.driver_runs += requests.len();
        let mut outcomes: Vec<Option<DriverOutcome>> = if requests.is_empty() {
            Vec::new()
        } else {
            self.evaluator
                .run(&requests)
                .into_iter()
                .map(Some)
                .collect()
        };
        outcomes.resize_with(requests.len(), || {
            Some(DriverOutcome::Abort(
                "the evaluator returned fewer outcomes than requests".into(),
            ))
        });

        let mut results = Vec::with_capacity(xs.len());
        for (x, slot) in xs.iter().zip(slots) {
            if st.abort.is_some() {
                results.push(aborted());
                continue;
            }
            let (id, raw, duplicate) = match slot {
                Slot::Cached(id, raw) => (id, Some(raw), true),
                Slot::Pending(id) => (id, st.seen.get(&key(x)).map(|(_, r)| r.clone()), true),
                Slot::Served(id, outcome) => {
                    let raw = match outcome {
                        Some(v) => Some(v),
                        // A journaled failure fails the same way again.
                        None => self.resolve(&mut st, id, x, DriverOutcome::Fail),
                    };
                    if self.restart.rejournal_served {
                        self.journal(&mut st, id, x, raw.as_deref());
                    }
                    remember(&mut st, id, x, raw.as_deref());
                    (id, raw, false)
                }
                Slot::Run(k) => {
                    let first = outcomes
                        .get_mut(k)
                        .and_then(Option::take)
                        .unwrap_or(DriverOutcome::Abort("missing outcome".into()));
                    let id = requests.get(k).map_or(0, |r| r.eval_id);
                    let raw = self.resolve(&mut st, id, x, first);
                    // Journal the completed evaluation before it counts: its values, or the
                    // failure that aborted the study (a driver that could not be run or read
                    // did not complete, and is not journaled).
                    let captured_abort = raw.is_none()
                        && st
                            .abort
                            .as_ref()
                            .is_some_and(|a| a.keyword == "failure_capture");
                    if raw.is_some() || captured_abort {
                        self.journal(&mut st, id, x, raw.as_deref());
                    }
                    remember(&mut st, id, x, raw.as_deref());
                    (id, raw, false)
                }
            };
            let residuals = raw.as_ref().map(|v| self.cal.transform.residuals(v));
            let ok = residuals
                .as_ref()
                .is_some_and(|r| r.iter().all(|v| v.is_finite()));
            if !ok {
                st.counts.failed += 1;
            }
            if record {
                st.history.push(HistoryEntry {
                    eval_id: id,
                    x: x.to_vec(),
                    responses: raw.clone(),
                    residuals: residuals.clone(),
                });
            }
            (self.on_event)(&EvalEvent::Evaluated {
                eval_id: id,
                duplicate,
                failed: !ok,
            });
            results.push(match residuals {
                Some(r) => Ok(r),
                None if st.abort.is_some() => aborted(),
                None => Err(EvalFailure::new(format!("evaluation {id} failed"))),
            });
        }
        results
    }
}

/// Put a completed evaluation's values in the cache; finite values also become the last
/// good point (continuation steps back toward it).
fn remember(st: &mut State, id: usize, x: &[f64], raw: Option<&[f64]>) {
    if let Some(v) = raw {
        st.seen.entry(key(x)).or_insert_with(|| (id, v.to_vec()));
        if v.iter().all(|f| f.is_finite()) {
            st.last_good = Some(x.to_vec());
        }
    }
}

/// See [`Problem::evaluation`].
pub fn build_evaluation(cal: &Calibration, eval_id: usize, x: &[f64]) -> Evaluation {
    Evaluation {
        format: ParamsFormat::Standard,
        eval_id: eval_id.to_string(),
        variables: cal
            .descriptors
            .iter()
            .zip(x)
            .map(|(d, v)| Variable {
                label: d.clone(),
                value: VarValue::Real(*v),
            })
            .collect(),
        functions: cal
            .function_labels
            .iter()
            .map(|l| FunctionRequest {
                label: l.clone(),
                asv: 1,
            })
            .collect(),
        derivative_variables: cal
            .descriptors
            .iter()
            .enumerate()
            .map(|(i, d)| DerivativeVariable {
                id: i + 1,
                descriptor: Some(d.clone()),
            })
            .collect(),
        analysis_components: Vec::new(),
        metadata: Vec::new(),
    }
}

impl<E: Evaluator + ?Sized> Residuals for Problem<'_, E> {
    fn n_params(&self) -> usize {
        self.cal.n_params()
    }

    fn n_residuals(&self) -> usize {
        self.cal.n_residuals()
    }

    fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
        let r = self
            .evaluate(&[x], true)
            .into_iter()
            .next()
            .unwrap_or_else(|| Err(EvalFailure::new("no result")))?;
        if r.len() != out.len() {
            return Err(EvalFailure::new(format!(
                "{} residuals, expected {}",
                r.len(),
                out.len()
            )));
        }
        out.copy_from_slice(&r);
        Ok(())
    }

    fn eval_batch(&self, xs: &[Vec<f64>]) -> Vec<Result<Vec<f64>, EvalFailure>> {
        let refs: Vec<&[f64]> = xs.iter().map(Vec::as_slice).collect();
        self.evaluate(&refs, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dakota::deck::parse_deck;

    const DECK: &str = "\
method
  nl2sol
variables
  continuous_design = 2
    initial_point 1 2
    descriptors 'x1' 'x2'
interface
  analysis_drivers = 'drv'
    fork
responses
  calibration_terms = 2
  numerical_gradients
  no_hessians
";

    /// A scripted driver: fails where `fails(x, attempt)` says so, else returns `x`; records
    /// every run.
    struct Mock<F: Fn(&[f64], usize) -> bool + Sync> {
        fails: F,
        runs: Mutex<Vec<(usize, Vec<f64>)>>,
    }

    impl<F: Fn(&[f64], usize) -> bool + Sync> Evaluator for Mock<F> {
        fn run(&self, requests: &[Request]) -> Vec<DriverOutcome> {
            let mut runs = self.runs.lock().unwrap();
            requests
                .iter()
                .map(|r| {
                    let x: Vec<f64> = r
                        .evaluation
                        .variables
                        .iter()
                        .map(|v| v.value.as_f64().unwrap())
                        .collect();
                    let attempt = runs.iter().filter(|(id, _)| *id == r.eval_id).count();
                    runs.push((r.eval_id, x.clone()));
                    if (self.fails)(&x, attempt) {
                        DriverOutcome::Fail
                    } else {
                        DriverOutcome::Values(x)
                    }
                })
                .collect()
        }
    }

    fn cal() -> Calibration {
        let deck = parse_deck(DECK).unwrap();
        Calibration::new(&deck, None, DECK).unwrap()
    }

    fn no_events(_: &EvalEvent) {}

    /// docs/dakota-protocol.md §3.5 f05: good point (1, 2), failing target (3, 4): Dakota tried
    /// (2, 3), (1.5, 2.5), …, (1.00195, 2.00195) and aborted after 10 halvings.
    #[test]
    fn continuation_halves_ten_times_then_aborts() {
        let cal = cal();
        let mock = Mock {
            fails: |x: &[f64], _| x[0] > 1.0,
            runs: Mutex::new(Vec::new()),
        };
        let p = Problem::new(&cal, &mock, FailureCapture::Continuation, true, &no_events);
        let mut out = [0.0; 2];
        assert!(p.eval(&[1.0, 2.0], &mut out).is_ok());
        assert!(p.eval(&[3.0, 4.0], &mut out).is_err());
        let log = p.finish();
        let runs = mock.runs.into_inner().unwrap();
        let pts: Vec<&Vec<f64>> = runs.iter().skip(2).map(|(_, x)| x).collect();
        assert_eq!(pts.len(), 10);
        for (k, x) in pts.iter().enumerate() {
            let rho = 0.5f64.powi(k as i32 + 1);
            assert_eq!(**x, vec![1.0 + 2.0 * rho, 2.0 + 2.0 * rho]);
        }
        assert!((pts[9][0] - 1.00195).abs() < 1e-5);
        assert!(runs.iter().skip(1).all(|(id, _)| *id == 2), "same eval id");
        let a = log.abort.unwrap();
        assert_eq!(a.eval_id, 2);
        assert_eq!(
            a.message,
            "Interval halving limit exceeded in continuation for evaluation 2: aborting..."
        );
    }

    /// A driver that only works close to its last successful point (a warm-started solver):
    /// continuation steps halfway, succeeds, then reaches the target.
    #[test]
    fn continuation_reaches_the_target_through_intermediate_points() {
        let cal = cal();
        let last = Mutex::new(vec![1.0, 2.0]);
        let mock = Mock {
            fails: |x: &[f64], _| {
                let mut l = last.lock().unwrap();
                let far = (x[0] - l[0]).abs() > 1.1;
                if !far {
                    *l = x.to_vec();
                }
                far
            },
            runs: Mutex::new(Vec::new()),
        };
        let p = Problem::new(&cal, &mock, FailureCapture::Continuation, true, &no_events);
        let mut out = [0.0; 2];
        p.eval(&[1.0, 2.0], &mut out).unwrap();
        p.eval(&[3.0, 4.0], &mut out).unwrap();
        assert_eq!(out, [3.0, 4.0]);
        let xs: Vec<f64> = mock
            .runs
            .into_inner()
            .unwrap()
            .iter()
            .map(|(_, x)| x[0])
            .collect();
        // 1 (good), 3 (fails), 2 (ok), 3 (ok: within 1.1 of 2)
        assert_eq!(xs, vec![1.0, 3.0, 2.0, 3.0]);
    }

    /// f01 abort, f02/f03 retry, f04 recover; repeated points come from the cache but take an
    /// id (Dakota: "13 total (11 new, 2 duplicate)").
    #[test]
    fn abort_retry_recover_and_cache() {
        let cal = cal();
        let fail_once = Mock {
            fails: |_: &[f64], attempt| attempt == 0,
            runs: Mutex::new(Vec::new()),
        };
        let p = Problem::new(&cal, &fail_once, FailureCapture::Retry(2), true, &no_events);
        let mut out = [0.0; 2];
        p.eval(&[1.0, 2.0], &mut out).unwrap();
        p.eval(&[1.0, 2.0], &mut out).unwrap();
        let b = p.eval_batch(&[vec![5.0, 6.0], vec![1.0, 2.0]]);
        assert_eq!(b[1].as_ref().unwrap(), &vec![1.0, 2.0]);
        let log = p.finish();
        assert_eq!(log.counts.total, 4);
        assert_eq!(log.counts.new, 2);
        assert_eq!(log.counts.duplicate, 2);
        assert_eq!(log.counts.driver_runs, 4); // two first attempts + two retries
        assert_eq!(log.lookup(&[5.0, 6.0]).unwrap().0, 3);
        assert_eq!(log.history.len(), 2); // the two eval() calls, not the batch

        let always = Mock {
            fails: |_: &[f64], _| true,
            runs: Mutex::new(Vec::new()),
        };
        let p = Problem::new(&cal, &always, FailureCapture::Retry(2), true, &no_events);
        assert!(p.eval(&[1.0, 2.0], &mut out).is_err());
        assert_eq!(
            p.finish().abort.unwrap().message,
            "Retry limit exceeded for evaluation 1.  Aborting..."
        );
        assert_eq!(always.runs.lock().unwrap().len(), 3);

        let p = Problem::new(&cal, &always, FailureCapture::Abort, true, &no_events);
        assert!(p.eval(&[1.0, 2.0], &mut out).is_err());
        // After an abort nothing runs any more.
        let before = always.runs.lock().unwrap().len();
        assert!(p.eval(&[7.0, 2.0], &mut out).is_err());
        assert_eq!(always.runs.lock().unwrap().len(), before);
        assert_eq!(
            p.finish().abort.unwrap().message,
            "Failure captured: aborting due to failure in evaluation 1..."
        );

        let p = Problem::new(
            &cal,
            &always,
            FailureCapture::Recover(vec![99.0, 98.0]),
            true,
            &no_events,
        );
        p.eval(&[1.0, 2.0], &mut out).unwrap();
        assert_eq!(out, [99.0, 98.0]);
        let p = Problem::new(
            &cal,
            &always,
            FailureCapture::Recover(vec![99.0]),
            true,
            &no_events,
        );
        assert!(p.eval(&[1.0, 2.0], &mut out).is_err());
        assert!(p
            .finish()
            .abort
            .unwrap()
            .message
            .contains("length of recovery"));
    }
}
