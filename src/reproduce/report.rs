//! `REPORT.md` and `report_table.csv` from the studies' outputs. Pure: data in, text out.
//!
//! The table lists every [`ReportRow`] of every study in run order: the paper's value, ours,
//! the relative difference (ours − paper)/|paper| (empty when the paper gives no number or
//! zero), and the tolerance within which a re-run must regenerate ours. The Markdown table is
//! written from the same rows with [`fmt_sig`] at [`MD_DIGITS`] significant digits, so a test
//! can check it cell by cell against the CSV (the report is never edited by hand). Then come
//! the causes of the differences, then one section per study with its figures.

use std::fmt::Write as _;

use super::{ReportRow, Scale, StudyOutput};

/// Significant digits of the numbers in REPORT.md's table.
pub const MD_DIGITS: usize = 4;
/// Marks around the Markdown table (for the regeneration test).
pub const TABLE_START: &str = "<!-- report-table:start -->";
pub const TABLE_END: &str = "<!-- report-table:end -->";
/// Rows repeated at the top of REPORT.md, when present.
pub const HEADLINE: &[&str] = &[
    "sec35_ratio_with_rotation",
    "sec35_ratio_pr_with_rotation",
    "sec35_ratio_without_rotation",
    "calib_dakota_inertia",
    "calib_builtin_inertia",
    "calib_static_poisson_dakota",
    "calib_static_poisson_builtin",
    "fig06_optimal_zeta_with_rotation",
    "fig08_largest_clean_d_delayed",
    "eq32_l_sq",
];
/// A remark after a headline row, where the bare number would mislead.
fn headline_note(id: &str) -> &'static str {
    match id {
        "sec35_ratio_pr_with_rotation" => {
            " (the continuum's Rayleigh factor explains only part of it, the rest is the \
             lattice's surface-wave dispersion at the picked frequency: its nearness to 1.93 is \
             partly coincidence; see its cause below)"
        }
        "calib_dakota_inertia" | "calib_builtin_inertia" => {
            " (identified by a match at one frequency, 2 MHz; see above)"
        }
        _ => "",
    }
}

/// What the paper's calibration amounts to, in words, from the calibrated-lattice rows
/// (`calib_*` of the band study), for the first solver that has them.
fn calibration_headline(rows: &[&ReportRow]) -> Option<String> {
    let get = |id: String| rows.iter().find(|r| r.id == id).map(|r| r.ours);
    let (solver, label) = [("dakota", "Dakota NL2SOL"), ("builtin", "built-in LM")]
        .into_iter()
        .find(|(s, _)| get(format!("calib_band_{s}_0deg_2_00mhz")).is_some())?;
    let at = |f: &str| get(format!("calib_band_{solver}_0deg_{f}"));
    let r2 = at("2_00mhz")?;
    let end = get(format!("calib_stopband_start_{solver}_0deg"))?;
    let top = get(format!("calib_stopband_end_{solver}"))?;
    let nu_static = get(format!("calib_static_poisson_{solver}"))?;
    let nu2 = get(format!("calib_eq75_nu_2mhz_{solver}"))?;
    let (r05, r1, r15) = (at("0_50mhz")?, at("1_00mhz")?, at("1_50mhz")?);
    Some(format!(
        "**What the paper's calibration amounts to.** The identified lattice ({label}) matches \
         copper's c_P/c_S = 1.9304 at one frequency only: its exact (Bloch) ratio along a bond is \
         {} at 2 MHz, just below the end of its lower S branch at {} MHz (the S stop band reaches \
         up to Ω_r/2π = {} MHz), and {}, {} and {} at 0.5, 1 and 1.5 MHz. It is not a lattice with \
         copper's Poisson ratio: its static (long-wave) Poisson ratio is {}, while Eq. 75 of the \
         2 MHz ratio gives {}, a near-resonance value that is not a material constant \
         (calib_band_* and calib_static_* rows; section \"The calibrated lattice across the band\").",
        fmt_sig(r2, 5),
        fmt_sig(end, 4),
        fmt_sig(top, 4),
        fmt_sig(r05, 4),
        fmt_sig(r1, 4),
        fmt_sig(r15, 4),
        fmt_sig(nu_static, 3),
        fmt_sig(nu2, 3)
    ))
}

/// Header of `report_table.csv`.
pub const CSV_HEADER: [&str; 8] = [
    "id",
    "quantity",
    "paper",
    "paper_value",
    "ours",
    "unit",
    "rel_diff",
    "tolerance",
];

/// `v` with `n` significant digits (plain decimals for 1e-4 ≤ |v| < 1e6, else scientific);
/// "—" for NaN, "∞" for infinities.
pub fn fmt_sig(v: f64, n: usize) -> String {
    if v.is_nan() {
        return "—".into();
    }
    if v.is_infinite() {
        return if v > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    let n = n.max(1);
    let mag = v.abs().log10().floor() as i32;
    if (-4..6).contains(&mag) {
        let decimals = (n as i32 - 1 - mag).max(0) as usize;
        let s = format!("{v:.decimals$}");
        // Rounding can carry into a new digit (9.9996 → 10.000): drop the extra decimal.
        let digits = s.chars().filter(|c| c.is_ascii_digit()).count();
        let lead_zeros = s
            .trim_start_matches('-')
            .chars()
            .take_while(|c| *c == '0' || *c == '.')
            .filter(|c| *c == '0')
            .count();
        if decimals > 0 && digits - lead_zeros > n {
            let d = decimals - 1;
            return format!("{v:.d$}");
        }
        s
    } else {
        format!("{:.*e}", n - 1, v)
    }
}

/// (ours − paper)/|paper|, or `None` when the paper gives no (non-zero) number.
pub fn rel_diff(r: &ReportRow) -> Option<f64> {
    match r.paper_value {
        Some(p) if p != 0.0 && p.is_finite() && r.ours.is_finite() => Some((r.ours - p) / p.abs()),
        _ => None,
    }
}

fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:?}"),
        _ => String::new(),
    }
}

/// `report_table.csv`: one row per report row, numbers in shortest round-trip form.
pub fn table_csv(rows: &[&ReportRow]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(CSV_HEADER);
    for r in rows {
        let _ = w.write_record([
            r.id.as_str(),
            r.quantity.as_str(),
            r.paper.as_str(),
            &num(r.paper_value),
            &num(Some(r.ours)),
            r.unit.as_str(),
            &num(rel_diff(r)),
            &format!("{:?}", r.tolerance),
        ]);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// A Markdown table cell: no pipes or line breaks.
fn cell(s: &str) -> String {
    s.replace('|', "/").replace('\n', " ")
}

/// " unit" after a value in prose, or nothing for a dimensionless row.
fn unit_suffix(r: &ReportRow) -> String {
    if r.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", r.unit)
    }
}

/// The Markdown cells of a row, in [`CSV_HEADER`] order minus the quantity's position kept:
/// id, quantity, paper, ours, unit, rel. diff, tolerance.
pub fn md_cells(r: &ReportRow) -> [String; 7] {
    [
        cell(&r.id),
        cell(&r.quantity),
        cell(&r.paper),
        fmt_sig(r.ours, MD_DIGITS),
        cell(&r.unit),
        rel_diff(r)
            .map(|d| format!("{} %", fmt_sig(100.0 * d, 3)))
            .unwrap_or_else(|| "—".into()),
        format!("{:e}", r.tolerance),
    ]
}

/// One finished study.
#[derive(Debug, Clone)]
pub struct StudyResult {
    /// File-stem-like name, e.g. `fig06_damping`.
    pub name: String,
    /// Heading.
    pub title: String,
    pub output: StudyOutput,
    /// Wall time (s).
    pub seconds: f64,
}

/// Facts about the whole run.
#[derive(Debug, Clone)]
pub struct ReportMeta {
    pub scale: Scale,
    /// Which calibration solver(s) ran and why ("Dakota 6.24 …" or "built-in: Dakota not found").
    pub solver_note: String,
    pub threads: usize,
    pub total_seconds: f64,
    /// Studies not run, with the reason.
    pub skipped: Vec<(String, String)>,
    /// The command line that produced the report.
    pub command: String,
}

/// REPORT.md.
pub fn report_markdown(results: &[StudyResult], meta: &ReportMeta) -> String {
    let rows: Vec<&ReportRow> = results.iter().flat_map(|r| r.output.rows.iter()).collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Reproduction of Liu, Fu, Tang, Kong & Xu (Acta Mechanica 2020) with mlsm\n"
    );
    let _ =
        writeln!(
        s,
        "Generated by `{}` ({}; {} worker threads; {} s in all). Every number below comes from \
         `report_table.csv`, written by the same run; nothing here is edited by hand. Regenerate \
         with `scripts/reproduce{}`.\n",
        meta.command,
        match meta.scale {
            Scale::Full => "full scale: the paper's model sizes",
            Scale::Quick => "**quick scale**: coarse CI-sized models, not the paper's sizes",
        },
        meta.threads,
        fmt_sig(meta.total_seconds, 3),
        if meta.scale == Scale::Quick { " --quick" } else { "" }
    );
    let _ = writeln!(s, "**Calibration solver:** {}\n", meta.solver_note);
    let head: Vec<&&ReportRow> = HEADLINE
        .iter()
        .filter_map(|id| rows.iter().find(|r| r.id == *id))
        .collect();
    if !head.is_empty() {
        let _ = writeln!(s, "## Headline\n");
        if let Some(text) = calibration_headline(&rows) {
            let _ = writeln!(s, "{text}\n");
        }
        for r in head {
            let _ = writeln!(
                s,
                "- {}: paper {}, ours **{}**{}{}.",
                r.quantity,
                r.paper,
                fmt_sig(r.ours, MD_DIGITS),
                unit_suffix(r),
                headline_note(&r.id)
            );
        }
        s.push('\n');
    }
    let _ = writeln!(s, "## The paper's numbers against this implementation\n");
    let _ = writeln!(
        s,
        "rel. diff = (ours − paper)/|paper|; tolerance = the relative difference within which a \
         re-run must regenerate ours (runs are deterministic and independent of the thread count). \
         Causes of the differences follow the table.\n"
    );
    let _ = writeln!(s, "{TABLE_START}");
    let _ = writeln!(
        s,
        "| id | quantity | paper | ours | unit | rel. diff | tolerance |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(s, "| {} |", md_cells(r).join(" | "));
    }
    let _ = writeln!(s, "{TABLE_END}\n");
    let _ = writeln!(s, "## Differences and their causes\n");
    for r in rows.iter().filter(|r| !r.cause.is_empty()) {
        let diff = rel_diff(r)
            .map(|d| format!(" ({} %)", fmt_sig(100.0 * d, 3)))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "- **{}** — paper {}, ours {}{}{diff}. {}",
            r.quantity,
            r.paper,
            fmt_sig(r.ours, MD_DIGITS),
            unit_suffix(r),
            r.cause
        );
    }
    s.push('\n');
    let _ = writeln!(s, "## Studies\n");
    let _ = writeln!(s, "| study | figures | tables | time (s) |");
    let _ = writeln!(s, "|---|---|---|---|");
    for r in results {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            r.name,
            r.output
                .figures
                .iter()
                .map(|f| format!("`{}.png`", f.name))
                .collect::<Vec<_>>()
                .join(", "),
            r.output
                .tables
                .iter()
                .map(|t| format!("`{}.csv`", t.name))
                .collect::<Vec<_>>()
                .join(", "),
            fmt_sig(r.seconds, 3)
        );
    }
    for (name, why) in &meta.skipped {
        let _ = writeln!(s, "| {name} | not run: {} | | |", cell(why));
    }
    s.push('\n');
    for r in results {
        let _ = writeln!(s, "### {}\n", r.title);
        s.push_str(r.output.markdown.trim_end());
        s.push_str("\n\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmt_sig_rounds_to_significant_digits() {
        assert_eq!(fmt_sig(1.63299, 4), "1.633");
        assert_eq!(fmt_sig(0.0247311, 3), "0.0247");
        assert_eq!(fmt_sig(19.974, 4), "19.97");
        assert_eq!(fmt_sig(9.99996, 4), "10.00");
        assert_eq!(fmt_sig(-0.12345, 2), "-0.12");
        assert_eq!(fmt_sig(1.5e-7, 3), "1.50e-7");
        assert_eq!(fmt_sig(f64::NAN, 3), "—");
        assert_eq!(fmt_sig(0.0, 3), "0");
    }

    #[test]
    fn rel_diff_needs_a_nonzero_paper_value() {
        let mut r = ReportRow {
            id: "a".into(),
            quantity: "q".into(),
            paper: "2".into(),
            paper_value: Some(2.0),
            ours: 1.5,
            unit: String::new(),
            tolerance: 1e-9,
            cause: String::new(),
        };
        assert_eq!(rel_diff(&r), Some(-0.25));
        r.paper_value = Some(0.0);
        assert_eq!(rel_diff(&r), None);
        r.paper_value = None;
        assert_eq!(rel_diff(&r), None);
    }
}
