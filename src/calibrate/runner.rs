//! The I/O side of `mlsm calibrate`: running the analysis driver as Dakota 6.24's fork
//! interface does (docs/dakota-protocol.md §1), or evaluating `mlsm dakota` in-process.
//!
//! Fork rules followed (experiment ids from docs/dakota-protocol.md):
//! * the driver string is split by [`split_driver`] (no shell, p20); a program starting with
//!   `./` or `../` is made absolute relative to the launch directory (Dakota's
//!   `resolve_driver_path`); the parameters and results file names are appended (p01);
//! * environment: `DAKOTA_PARAMETERS_FILE` and `DAKOTA_RESULTS_FILE` (the names without the
//!   per-driver suffix, p04b); `PATH` is `[<workdir>:].:<launch dir>:` before the inherited
//!   `PATH` (plus the directory of the running `mlsm`, so that a deck's `mlsm` resolves as when
//!   `mlsm calibrate` runs the real Dakota);
//! * names: as given, or `/tmp/dakota_params_XXXXXXXX` and `/tmp/dakota_results_XXXXXXXX` when
//!   the deck names none (p15); `file_tag` appends `.N` (p12), and concurrent evaluations with
//!   named files enable it automatically (p16); with several drivers each gets its own `.k`
//!   suffix and their values are added (p04b);
//! * a stale results file is deleted before the run unless `allow_existing_results` (s16b,
//!   s16c); a missing results file aborts (s16); the exit status is ignored (f10); a driver that
//!   cannot be started aborts (f28, f29); a driver **killed by a signal is a failed
//!   evaluation**, where Dakota aborts (f14; the departure is §8);
//! * `analysis_components` are split between the drivers in equal shares, each tagged with its
//!   driver string (§5); `batch [size N]` sends up to N evaluations in one parameters file
//!   (ids `<batch>:<eval>`, tag = batch number) and reads one results file of `#`-separated
//!   sets or a JSON array (§2.7);
//! * files are deleted after each evaluation unless `file_save`; `file_save` without `file_tag`
//!   renames them to `name.N` afterwards (p13, p13b); temporary names with `file_save` stay in
//!   the temporary directory (p15b);
//! * `work_directory named 'wd' directory_tag` runs each evaluation in `wd.N` with the relative
//!   file names (p14); without `named` the directory is `/tmp/dakota_work_XXXXXXXX[.N]`;
//!   `link_files` become symlinks, `copy_files` copies, `replace` recreates an existing
//!   directory; the directory is removed afterwards unless `directory_save` (p14b, p14c);
//! * `asynchronous evaluation_concurrency K` runs up to K drivers at once (p16); without a
//!   number all points of a batch run at once. Each run writes only its own slot, so the
//!   outcome does not depend on which process finishes first.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use rayon::prelude::*;

use crate::dakota::deck::{CalibrationDeck, Concurrency, WorkDirectory};
use crate::dakota::params::{
    parse_parameters, write_parameters, AnalysisComponent, Evaluation, ParamsFormat,
};
use crate::dakota::results::{write_fail, write_results, ResultsFormat};
use crate::driver::{Driver, Outcome};

use super::command::split_driver;
use super::error::CalibrateError;
use super::problem::{interpret_results, DriverOutcome, Evaluator, Request, RestartSink};
use super::setup::keyword_line;

/// Each driver's share of the analysis components as the parameters file lists them: the
/// component, then the driver string as written in the deck (`c1 AC_1:drv.py --flag a`).
pub fn driver_components<'a>(
    drivers: &[String],
    share: impl Fn(usize) -> &'a [String],
) -> Vec<Vec<AnalysisComponent>> {
    drivers
        .iter()
        .enumerate()
        .map(|(k, d)| {
            share(k)
                .iter()
                .map(|c| AnalysisComponent {
                    component: c.clone(),
                    driver: d.clone(),
                })
                .collect()
        })
        .collect()
}

/// `eval` as driver `k` receives it: with that driver's analysis components.
fn for_driver(eval: &Evaluation, components: &[AnalysisComponent]) -> Evaluation {
    Evaluation {
        analysis_components: components.to_vec(),
        ..eval.clone()
    }
}

/// Everything the fork evaluator needs, taken from the deck.
#[derive(Debug, Clone, PartialEq)]
pub struct ForkSettings {
    /// Dakota's working directory: the deck's directory.
    pub launch_dir: PathBuf,
    /// Each analysis driver split into words.
    pub drivers: Vec<Vec<String>>,
    /// Each driver's `analysis_components`, tagged with the driver string as written (what
    /// Dakota puts after `AC_i:`; docs/dakota-protocol.md §5).
    pub components: Vec<Vec<AnalysisComponent>>,
    /// Deck line of `analysis_drivers`.
    pub driver_line: usize,
    /// `parameters_file`, if named.
    pub parameters_file: Option<String>,
    /// `results_file`, if named.
    pub results_file: Option<String>,
    /// `file_tag` (or enabled automatically for concurrent runs with named files).
    pub file_tag: bool,
    /// `file_save`.
    pub file_save: bool,
    /// Parameters file format.
    pub parameters_format: ParamsFormat,
    /// Results file format.
    pub results_format: ResultsFormat,
    /// `work_directory`.
    pub work_directory: Option<WorkDirectory>,
    /// `allow_existing_results`.
    pub allow_existing_results: bool,
    /// Drivers run at once (≥ 1; `usize::MAX` for "all of a batch").
    pub concurrency: usize,
    /// `batch [size N]`: evaluations per driver run (`usize::MAX` without `size`).
    pub batch: Option<usize>,
    /// Directories put on `PATH` after Dakota's `.:<launch dir>`.
    pub extra_path: Vec<PathBuf>,
}

impl ForkSettings {
    /// Settings from the deck; `launch_dir` is the directory the deck runs in.
    pub fn from_deck(
        deck: &CalibrationDeck,
        deck_text: &str,
        launch_dir: &Path,
        extra_path: Vec<PathBuf>,
    ) -> Result<Self, CalibrateError> {
        let i = &deck.interface;
        let driver_line = keyword_line(deck_text, &["analysis_drivers", "analysis_driver"]);
        let mut drivers = Vec::with_capacity(i.analysis_drivers.len());
        for d in &i.analysis_drivers {
            let words = split_driver(d).map_err(|e| CalibrateError::DriverCommand {
                line: driver_line,
                driver: d.clone(),
                message: e.to_string(),
            })?;
            drivers.push(words);
        }
        let (concurrency, batch) = match i.concurrency {
            Concurrency::Synchronous => (1, None),
            Concurrency::Asynchronous {
                evaluation_concurrency,
            } => (evaluation_concurrency.unwrap_or(usize::MAX).max(1), None),
            Concurrency::Batch { size } => {
                if i.analysis_drivers.len() > 1 {
                    return Err(CalibrateError::Unsupported {
                        line: keyword_line(deck_text, &["batch"]),
                        keyword: "batch".into(),
                        message: "batch mode with several analysis_drivers: Dakota 6.24 does \
                                  not support it either; give one driver"
                            .into(),
                    });
                }
                (usize::MAX, Some(size.unwrap_or(usize::MAX)))
            }
        };
        Ok(ForkSettings {
            launch_dir: launch_dir.to_path_buf(),
            drivers,
            components: driver_components(&i.analysis_drivers, |k| i.components_of(k)),
            driver_line,
            parameters_file: i.parameters_file.clone(),
            results_file: i.results_file.clone(),
            file_tag: i.effective_file_tag(),
            file_save: i.file_save,
            parameters_format: i.parameters_format,
            results_format: i.results_format,
            work_directory: i.work_directory.clone(),
            allow_existing_results: i.allow_existing_results,
            concurrency,
            batch,
            extra_path,
        })
    }
}

/// Runs the driver as a child process per evaluation (the fork interface).
#[derive(Debug)]
pub struct ForkEvaluator {
    s: ForkSettings,
    /// Batches run so far (batch mode numbers them from 1).
    batches: std::sync::atomic::AtomicUsize,
    /// Base of temporary work directories (`/tmp/dakota_work_XXXXXXXX`) when the deck names
    /// none.
    temp_work_base: Option<PathBuf>,
}

/// An OS error message without Rust's ` (os error N)` suffix, as `strerror` prints it.
fn strerror(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(k) => s[..k].to_string(),
        None => s,
    }
}

/// A fresh name `<temp dir>/<prefix>XXXXXXXX` that does not exist (the file is created to
/// reserve the name, then removed).
fn temp_name(prefix: &str) -> Result<PathBuf, String> {
    let f = tempfile::Builder::new()
        .prefix(prefix)
        .rand_bytes(8)
        .tempfile()
        .map_err(|e| format!("cannot create a temporary file: {}", strerror(&e)))?;
    let path = f.path().to_path_buf();
    drop(f); // deletes it
    Ok(path)
}

/// Match a file name against a pattern with `*` and `?` (the wildcards Dakota expands in
/// `link_files` and `copy_files`).
fn wildcard_match(pattern: &[char], name: &[char]) -> bool {
    match (pattern.first(), name.first()) {
        (None, None) => true,
        (Some('*'), _) => {
            wildcard_match(&pattern[1..], name)
                || (!name.is_empty() && wildcard_match(pattern, &name[1..]))
        }
        (Some('?'), Some(_)) => wildcard_match(&pattern[1..], &name[1..]),
        (Some(p), Some(n)) if p == n => wildcard_match(&pattern[1..], &name[1..]),
        _ => false,
    }
}

/// The paths an item of `link_files`/`copy_files` stands for (wildcards in the last component).
fn expand_item(launch_dir: &Path, item: &str) -> Vec<PathBuf> {
    let path = launch_dir.join(item);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if !name.contains(['*', '?']) {
        return if path.exists() {
            vec![path]
        } else {
            Vec::new()
        };
    }
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let pat: Vec<char> = name.chars().collect();
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(Result::ok)
                .filter(|e| {
                    let n: Vec<char> = e.file_name().to_string_lossy().chars().collect();
                    wildcard_match(&pat, &n)
                })
                .map(|e| e.path())
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

fn copy_recursive(src: &Path, dst: &Path) -> std::io::Result<()> {
    if src.is_dir() {
        std::fs::create_dir_all(dst)?;
        let mut entries: Vec<_> = std::fs::read_dir(src)?.filter_map(Result::ok).collect();
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            copy_recursive(&e.path(), &dst.join(e.file_name()))?;
        }
        Ok(())
    } else {
        std::fs::copy(src, dst).map(|_| ())
    }
}

impl ForkEvaluator {
    /// An evaluator for these settings.
    pub fn new(s: ForkSettings) -> Result<Self, CalibrateError> {
        let temp_work_base = match &s.work_directory {
            Some(w) if w.named.is_none() => {
                Some(
                    temp_name("dakota_work_").map_err(|m| CalibrateError::Unsupported {
                        line: s.driver_line,
                        keyword: "work_directory".into(),
                        message: m,
                    })?,
                )
            }
            _ => None,
        };
        Ok(ForkEvaluator {
            s,
            batches: std::sync::atomic::AtomicUsize::new(0),
            temp_work_base,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &ForkSettings {
        &self.s
    }

    fn path_env(&self, workdir: Option<&Path>) -> OsString {
        let mut dirs: Vec<PathBuf> = Vec::new();
        if let Some(w) = workdir {
            dirs.push(w.to_path_buf());
        }
        dirs.push(PathBuf::from("."));
        dirs.push(self.s.launch_dir.clone());
        dirs.extend(self.s.extra_path.iter().cloned());
        if let Some(p) = std::env::var_os("PATH") {
            dirs.extend(std::env::split_paths(&p));
        }
        std::env::join_paths(dirs).unwrap_or_default()
    }

    /// Create (or reuse) the work directory of one evaluation; returns it and whether it was
    /// created here.
    fn work_dir(&self, w: &WorkDirectory, eval_id: usize) -> Result<(PathBuf, bool), String> {
        let base = match (&w.named, &self.temp_work_base) {
            (Some(n), _) => self.s.launch_dir.join(n),
            (None, Some(t)) => t.clone(),
            (None, None) => return Err("no work directory name".into()),
        };
        let dir = if w.directory_tag {
            let mut s = base.into_os_string();
            s.push(format!(".{eval_id}"));
            PathBuf::from(s)
        } else {
            base
        };
        let cannot = |what: &str, e: std::io::Error| {
            format!(
                "Error: could not {what} directory \"{}\"; {}",
                dir.display(),
                strerror(&e)
            )
        };
        if dir.exists() && w.replace {
            std::fs::remove_dir_all(&dir).map_err(|e| cannot("remove", e))?;
        }
        let created = !dir.exists();
        if created {
            std::fs::create_dir_all(&dir).map_err(|e| cannot("create", e))?;
        } else if !dir.is_dir() {
            return Err(format!(
                "Error: Directory \"{}\" exists (permitted), but is not a directory.",
                dir.display()
            ));
        }
        for item in &w.link_files {
            for src in expand_item(&self.s.launch_dir, item) {
                let Some(name) = src.file_name() else {
                    continue;
                };
                let dst = dir.join(name);
                if dst.symlink_metadata().is_ok() {
                    continue;
                }
                let abs = std::fs::canonicalize(&src).unwrap_or(src.clone());
                std::os::unix::fs::symlink(&abs, &dst).map_err(|e| cannot("link into", e))?;
            }
        }
        for item in &w.copy_files {
            for src in expand_item(&self.s.launch_dir, item) {
                let Some(name) = src.file_name() else {
                    continue;
                };
                let dst = dir.join(name);
                if dst.symlink_metadata().is_ok() {
                    continue;
                }
                copy_recursive(&src, &dst).map_err(|e| cannot("copy into", e))?;
            }
        }
        Ok((dir, created))
    }

    /// Run the driver(s) for `reqs` in the evaluation's (or batch's) work directory; `tag` is
    /// the evaluation id, or the batch number in batch mode.
    fn run_tagged(&self, reqs: &[Request], tag: usize, batch: bool) -> Vec<DriverOutcome> {
        let all = |o: DriverOutcome| vec![o; reqs.len()];
        let (dir, created) = match &self.s.work_directory {
            None => (self.s.launch_dir.clone(), false),
            Some(w) => match self.work_dir(w, tag) {
                Ok(d) => d,
                Err(m) => return all(DriverOutcome::Abort(m)),
            },
        };
        let outcomes = self.run_in(reqs, tag, batch, &dir).unwrap_or_else(all);
        if created
            && !self
                .s
                .work_directory
                .as_ref()
                .is_some_and(|w| w.directory_save)
        {
            std::fs::remove_dir_all(&dir).ok();
        }
        outcomes
    }

    /// One driver run on `reqs` (one evaluation, or a batch): the outcomes of each, summed
    /// over the drivers; `Err` aborts them all.
    fn run_in(
        &self,
        reqs: &[Request],
        tag: usize,
        batch: bool,
        dir: &Path,
    ) -> Result<Vec<DriverOutcome>, DriverOutcome> {
        let id = tag;
        let what = if batch {
            format!("batch {tag}")
        } else {
            format!("evaluation {tag}")
        };
        let tagged = |name: String| {
            if self.s.file_tag {
                format!("{name}.{id}")
            } else {
                name
            }
        };
        let pick = |given: &Option<String>, prefix: &str| -> Result<String, String> {
            match given {
                Some(n) => Ok(tagged(n.clone())),
                None => temp_name(prefix).map(|p| tagged(p.to_string_lossy().into_owned())),
            }
        };
        let (pbase, rbase) = match (
            pick(&self.s.parameters_file, "dakota_params_"),
            pick(&self.s.results_file, "dakota_results_"),
        ) {
            (Ok(p), Ok(r)) => (p, r),
            (Err(m), _) | (_, Err(m)) => return Err(DriverOutcome::Abort(m)),
        };
        let path_env = self.path_env(self.s.work_directory.as_ref().map(|_| dir));
        let multi = self.s.drivers.len() > 1;
        let mut sum: Vec<Option<DriverOutcome>> = vec![None; reqs.len()];
        for (k, words) in self.s.drivers.iter().enumerate() {
            let suffix = |b: &str| {
                if multi {
                    format!("{b}.{}", k + 1)
                } else {
                    b.to_string()
                }
            };
            let (pname, rname) = (suffix(&pbase), suffix(&rbase));
            let (ppath, rpath) = (dir.join(&pname), dir.join(&rname));
            let components = self.s.components.get(k).map_or(&[][..], Vec::as_slice);
            let evals: Vec<Evaluation> = reqs
                .iter()
                .map(|r| {
                    let mut e = for_driver(&r.evaluation, components);
                    if batch {
                        // Dakota 6.24 batch ids: `<batch>:<eval>` (docs/dakota-protocol.md §2.1).
                        e.eval_id = format!("{tag}:{}", r.eval_id);
                    }
                    e
                })
                .collect();
            let params_text = write_parameters(&evals, self.s.parameters_format);
            if let Err(e) = std::fs::write(&ppath, &params_text) {
                return Err(DriverOutcome::Abort(format!(
                    "Error: cannot write parameters file \"{pname}\" for {what}: {}",
                    strerror(&e)
                )));
            }
            if !self.s.allow_existing_results {
                std::fs::remove_file(&rpath).ok();
            }
            let Some((program, args)) = words.split_first() else {
                return Err(DriverOutcome::Abort("empty analysis driver".into()));
            };
            let program = if program.starts_with("./") || program.starts_with("../") {
                self.s.launch_dir.join(program).into_os_string()
            } else {
                OsString::from(program)
            };
            let status = Command::new(&program)
                .args(args)
                .arg(&pname)
                .arg(&rname)
                .current_dir(dir)
                .env("DAKOTA_PARAMETERS_FILE", &pbase)
                .env("DAKOTA_RESULTS_FILE", &rbase)
                .env("PATH", &path_env)
                .status();
            let finish = |out| {
                self.cleanup(dir, &pname, &rname, id);
                out
            };
            match status {
                Err(e) => {
                    return finish(Err(DriverOutcome::Abort(format!(
                        "Fork application failure, aborting. System error message: {} \
                         (driver `{}`)",
                        strerror(&e),
                        program.to_string_lossy()
                    ))))
                }
                Ok(st) => {
                    use std::os::unix::process::ExitStatusExt;
                    if let Some(sig) = st.signal() {
                        // Dakota 6.24 aborts here whatever failure_capture says; the fallback
                        // counts a failed evaluation instead, so that a driver killed by a
                        // scheduler (srun, a time limit) gets failure_capture
                        // (docs/dakota-protocol.md §8).
                        eprintln!(
                            "mlsm calibrate: {what}: the driver `{}` was killed by signal \
                             {sig}: a failed evaluation (failure_capture applies)",
                            program.to_string_lossy()
                        );
                        return finish(Ok(vec![DriverOutcome::Fail; reqs.len()]));
                    }
                }
            }
            let text = match std::fs::read(&rpath) {
                Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
                Err(_) => {
                    return finish(Err(DriverOutcome::Abort(format!(
                        "Error: cannot open results file \"{rname}\" for {what} (the driver \
                         wrote no results file)"
                    ))))
                }
            };
            let sets = if batch {
                split_batch_results(&text, self.s.results_format, reqs.len()).map_err(|m| {
                    DriverOutcome::Abort(format!(
                        "Error(s) encountered reading batch results file {rname}: {m}"
                    ))
                })
            } else {
                Ok(vec![text])
            };
            self.cleanup(dir, &pname, &rname, id);
            let sets = sets?;
            for ((slot, req), set) in sum.iter_mut().zip(reqs).zip(&sets) {
                let out = interpret_results(set, req, self.s.results_format, &rname);
                *slot = Some(match (slot.take(), out) {
                    (None, o) => o,
                    (Some(DriverOutcome::Values(a)), DriverOutcome::Values(b)) => {
                        DriverOutcome::Values(a.iter().zip(&b).map(|(x, y)| x + y).collect())
                    }
                    (Some(DriverOutcome::Abort(m)), _) | (_, DriverOutcome::Abort(m)) => {
                        DriverOutcome::Abort(m)
                    }
                    _ => DriverOutcome::Fail,
                });
            }
        }
        Ok(sum
            .into_iter()
            .map(|o| o.unwrap_or_else(|| DriverOutcome::Abort("no analysis driver".into())))
            .collect())
    }

    /// Delete (or, with `file_save`, keep or rename) the files of one driver run.
    fn cleanup(&self, dir: &Path, pname: &str, rname: &str, id: usize) {
        let temp = |given: &Option<String>| given.is_none();
        for (name, given) in [
            (pname, &self.s.parameters_file),
            (rname, &self.s.results_file),
        ] {
            let path = dir.join(name);
            if !self.s.file_save {
                std::fs::remove_file(&path).ok();
            } else if !self.s.file_tag && !temp(given) {
                let mut to = path.clone().into_os_string();
                to.push(format!(".{id}"));
                std::fs::rename(&path, PathBuf::from(to)).ok();
            }
        }
    }
}

impl Evaluator for ForkEvaluator {
    fn run(&self, requests: &[Request]) -> Vec<DriverOutcome> {
        if let Some(size) = self.s.batch {
            let mut out = Vec::with_capacity(requests.len());
            for group in requests.chunks(size.max(1)) {
                let b = self
                    .batches
                    .fetch_add(1, std::sync::atomic::Ordering::SeqCst)
                    + 1;
                out.extend(self.run_tagged(group, b, true));
            }
            return out;
        }
        let one = |r: &Request| {
            self.run_tagged(std::slice::from_ref(r), r.eval_id, false)
                .pop()
                .unwrap_or_else(|| DriverOutcome::Abort("no outcome".into()))
        };
        let chunk = self.s.concurrency.clamp(1, requests.len().max(1));
        if chunk == 1 {
            return requests.iter().map(one).collect();
        }
        let mut out = Vec::with_capacity(requests.len());
        for group in requests.chunks(chunk) {
            let outcomes: Vec<DriverOutcome> = std::thread::scope(|scope| {
                let handles: Vec<_> = group.iter().map(|r| scope.spawn(move || one(r))).collect();
                handles
                    .into_iter()
                    .map(|h| {
                        h.join().unwrap_or_else(|_| {
                            DriverOutcome::Abort("a driver thread panicked".into())
                        })
                    })
                    .collect()
            });
            out.extend(outcomes);
        }
        out
    }
}

/// The result sets of a batch results file (docs/dakota-protocol.md §2.7): standard sets
/// separated by lines starting with `#`, or a JSON array of result objects; `n` expected.
pub fn split_batch_results(
    text: &str,
    format: ResultsFormat,
    n: usize,
) -> Result<Vec<String>, String> {
    let sets: Vec<String> = match format {
        ResultsFormat::Json => {
            let v: serde_json::Value =
                serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
            let arr = v
                .as_array()
                .ok_or("a JSON batch results file must be an array of result objects")?;
            arr.iter().map(|e| e.to_string()).collect()
        }
        _ => {
            let mut sets = vec![String::new()];
            for line in text.split_inclusive('\n') {
                if line.trim_start().starts_with('#') {
                    sets.push(String::new());
                } else if let Some(last) = sets.last_mut() {
                    last.push_str(line);
                }
            }
            sets
        }
    };
    if sets.len() != n {
        return Err(format!(
            "{} result set(s) for the {n} evaluations of the batch (sets are separated by lines \
             starting with `#`, or are the elements of a JSON array)",
            sets.len()
        ));
    }
    Ok(sets)
}

/// Appends journal records to the restart file (`--write-restart`), each with one `write`
/// on a file opened for appending, then `fsync`, before the evaluation counts
/// (docs/dakota-protocol.md §7).
#[derive(Debug)]
pub struct RestartWriter {
    file: std::sync::Mutex<std::fs::File>,
}

impl RestartWriter {
    /// A new journal at `path` (an existing file is replaced, as Dakota replaces its restart
    /// file), starting with `header`.
    pub fn create(path: &Path, header: &str) -> std::io::Result<Self> {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(true)
            .open(path)?;
        f.write_all(header.as_bytes())?;
        f.sync_data()?;
        drop(f);
        Self::resume(path, None)
    }

    /// Continue the journal at `path`, first cutting it to `valid_len` bytes (a torn last
    /// record dropped) when given.
    pub fn resume(path: &Path, valid_len: Option<u64>) -> std::io::Result<Self> {
        if let Some(len) = valid_len {
            let f = std::fs::OpenOptions::new().write(true).open(path)?;
            f.set_len(len)?;
            f.sync_data()?;
        }
        let f = std::fs::OpenOptions::new().append(true).open(path)?;
        Ok(RestartWriter {
            file: std::sync::Mutex::new(f),
        })
    }
}

impl RestartSink for RestartWriter {
    fn append(&self, line: &str) -> Result<(), String> {
        use std::io::Write;
        let mut f = self
            .file
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        f.write_all(line.as_bytes())
            .and_then(|()| f.sync_data())
            .map_err(|e| strerror(&e))
    }
}

/// If a driver is `mlsm dakota --config FILE` run by this very executable, the path of the base
/// configuration (relative to `launch_dir`). Anything else (other options, files given, a
/// different program, a work directory) is forked.
pub fn in_process_config(
    words: &[String],
    launch_dir: &Path,
    extra_path: &[PathBuf],
    self_exe: &Path,
) -> Option<PathBuf> {
    let (program, rest) = words.split_first()?;
    let found = if program.contains('/') {
        Some(launch_dir.join(program))
    } else {
        let mut dirs = vec![launch_dir.to_path_buf()];
        dirs.extend(extra_path.iter().cloned());
        if let Some(p) = std::env::var_os("PATH") {
            dirs.extend(std::env::split_paths(&p));
        }
        dirs.into_iter()
            .map(|d| {
                if d == Path::new(".") {
                    launch_dir.join(program)
                } else {
                    d.join(program)
                }
            })
            .find(|p| p.is_file())
    }?;
    let same = match (
        std::fs::canonicalize(&found),
        std::fs::canonicalize(self_exe),
    ) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if !same {
        return None;
    }
    let (sub, opts) = rest.split_first()?;
    if sub != "dakota" {
        return None;
    }
    let mut config = None;
    let mut it = opts.iter();
    while let Some(o) = it.next() {
        if o == "--config" || o == "-c" {
            config = Some(it.next()?.clone());
        } else if let Some(v) = o.strip_prefix("--config=") {
            config = Some(v.to_string());
        } else if o == "--threads" {
            it.next()?; // results do not depend on the thread count
        } else if o.starts_with("--threads=") {
        } else {
            return None;
        }
    }
    config.map(|c| launch_dir.join(c))
}

/// Evaluates `mlsm dakota` in-process: the same text pipeline as a forked run (parameters
/// written in the deck's format and parsed back, so the variables carry the file's 16
/// significant digits; results written in the driver's format and read by Dakota's rules), so
/// the numbers are the same as forking gives.
pub struct InProcessEvaluator {
    driver: Driver,
    parameters_format: ParamsFormat,
    results_format: ResultsFormat,
    components: Vec<AnalysisComponent>,
}

impl InProcessEvaluator {
    /// An in-process evaluator running `driver` (built from the deck's `--config` file); the
    /// formats are the deck's `parameters_format` and `results_format`, `components` the
    /// deck's analysis components (written into the parameters as for a forked driver).
    pub fn new(
        driver: Driver,
        parameters_format: ParamsFormat,
        results_format: ResultsFormat,
        components: Vec<AnalysisComponent>,
    ) -> Self {
        InProcessEvaluator {
            driver,
            parameters_format,
            results_format,
            components,
        }
    }

    fn run_one(&self, req: &Request) -> DriverOutcome {
        let id = req.eval_id;
        let no_results = |why: String| {
            DriverOutcome::Abort(format!(
                "Error: cannot open results file for evaluation {id} (the in-process `mlsm \
                 dakota` wrote none: {why})"
            ))
        };
        let text = write_parameters(
            &[for_driver(&req.evaluation, &self.components)],
            self.parameters_format,
        );
        let evals = match parse_parameters(&text) {
            Ok(e) => e,
            Err(e) => return no_results(e.to_string()),
        };
        let Some(ev) = evals.first() else {
            return no_results("no evaluation in the parameters".into());
        };
        let fmt = self.driver.settings.results_format;
        let body = match self.driver.evaluate(ev) {
            Err(e) => return no_results(e.to_string()),
            Ok(Outcome::Fail(_)) => write_fail(fmt),
            Ok(Outcome::Responses(r)) => match write_results(&r, fmt) {
                Ok(t) => t,
                Err(e) => return no_results(e.to_string()),
            },
        };
        interpret_results(&body, req, self.results_format, "(in-process results)")
    }
}

impl Evaluator for InProcessEvaluator {
    fn run(&self, requests: &[Request]) -> Vec<DriverOutcome> {
        // Each request writes its own slot: the result does not depend on the thread count.
        requests.par_iter().map(|r| self.run_one(r)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wildcards() {
        let m = |p: &str, n: &str| {
            wildcard_match(
                &p.chars().collect::<Vec<_>>(),
                &n.chars().collect::<Vec<_>>(),
            )
        };
        assert!(m("*.dat", "a.dat"));
        assert!(m("a?c", "abc"));
        assert!(!m("a?c", "ac"));
        assert!(m("*", ""));
        assert!(!m("*.dat", "a.dat.bak"));
    }

    #[test]
    fn strerror_drops_the_rust_suffix() {
        let e = std::io::Error::from_raw_os_error(2);
        assert_eq!(strerror(&e), "No such file or directory");
    }
}
