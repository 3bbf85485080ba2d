//! The dispersion study of the paper's Sec. 5 as runs of the simulator: the base
//! configuration is validated once, [`crate::analysis::dispersion::StudyPlan`] decides one Ricker run
//! per frequency, each run is the base with typed [`Override`]s (no text re-parsed), and the
//! plan measures and fits the results (module docs of [`crate::analysis::dispersion`]). The runs are
//! independent and go in parallel (rayon); each writes its own result slot, so the study is
//! the same for any thread count.

use rayon::prelude::*;

use crate::analysis::dispersion::{
    progress_line, DispersionError, DispersionOptions, DispersionStudy, FrequencyResult, RickerRun,
    StudyPlan,
};
use crate::config::{parse_config, Override, RawConfig, Setup};
use crate::error::ConfigError;

impl RickerRun {
    /// The overrides that make the base configuration this run.
    pub fn overrides(&self) -> Result<Vec<Override>, ConfigError> {
        Ok(vec![
            Override::new("source.enabled", true)?,
            Override::new("source.wavelet", "ricker")?,
            Override::new("source.frequency", self.f_mhz)?,
            Override::new("source.period", self.period_us)?,
            Override::new("source.delay", self.delay_us)?,
            Override::new("time.duration", self.duration_us)?,
        ])
    }
}

/// Run the study on the configuration `base` (named `name` in messages). `progress` receives
/// one line per finished frequency.
pub fn dispersion(
    base: &RawConfig,
    name: &str,
    options: &DispersionOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<DispersionStudy, DispersionError> {
    options.check()?;
    let setup = Setup::from_raw(base, name)?;
    let plan = StudyPlan::new(&setup, options)?;
    let runs = plan.runs();
    let n = runs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<FrequencyResult, DispersionError>> = runs
        .par_iter()
        .enumerate()
        .map(|(k, run)| {
            let setup = Setup::from_raw(&base.with(&run.overrides()?, name)?, name)?;
            let out = setup
                .run(|_, _| {})
                .map_err(|failure| DispersionError::Run {
                    f_mhz: run.f_mhz,
                    failure,
                })?;
            let res = plan.measure(k, &setup, &out.traces)?;
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(&progress_line(&res, d, n));
            Ok(res)
        })
        .collect();
    let mut frequencies = Vec::with_capacity(n);
    for r in results {
        frequencies.push(r?);
    }
    Ok(plan.finish(frequencies))
}

/// [`dispersion`] on configuration text with `--set` texts.
pub fn run_study(
    text: &str,
    name: &str,
    overrides: &[String],
    options: &DispersionOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<DispersionStudy, DispersionError> {
    options.check()?;
    dispersion(
        &parse_config(text, name, overrides)?,
        name,
        options,
        progress,
    )
}
