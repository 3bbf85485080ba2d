//! Debugging aids (ignored). `OPTIM_SURVEY=FILE` runs every NIST (16-digit
//! rounded) and MGH case with the settings `mlsm calibrate` derives from the
//! three deck variants of `scripts/nist-decks` and writes one tab-separated
//! line per variant and case, `variant case evals solved f`: the same
//! numbers the decks give through the binary (`docs/nist.md`), in a
//! second; also Watson with n = 9 and 12, which no deck runs. `OPTIM_MGH=ID` or `OPTIM_NIST=NAME/START` prints the iterations
//! of one case (`OPTIM_MGH_N=12` with `OPTIM_MGH=20`: Watson with n = 12).

use super::mgh::problems;
use super::nist::{load, NAMES};
use super::support::deck_tight;
use crate::optim::{minimize, Bounds, JacobianMethod, Settings};
use std::fmt::Write;

#[test]
#[ignore]
fn survey() {
    let Ok(path) = std::env::var("OPTIM_SURVEY") else {
        return;
    };
    let tight = deck_tight();
    let variants = [
        ("tight", tight.clone()),
        (
            "tight-central",
            Settings {
                jacobian: JacobianMethod::CentralDifference,
                ..tight.clone()
            },
        ),
        (
            "defaults",
            Settings {
                // What `mlsm calibrate` uses for a deck that leaves the
                // limits unset (`calibrate::setup::BUILTIN_MAX_ITERATIONS`).
                max_iterations: 1000,
                max_function_evaluations: 1000,
                ..tight
            },
        ),
    ];
    let mut out = String::new();
    for (variant, s) in &variants {
        for p in problems() {
            let rep = minimize(&p, &p.x0, &Bounds::unbounded(p.n), s).unwrap();
            let f = 2.0 * rep.cost.unwrap();
            let ok = p.solved(f).is_some();
            writeln!(
                out,
                "{variant}\tmgh-{:02}\t{}\t{ok}\t{f:e}",
                p.id,
                rep.evaluations.total()
            )
            .unwrap();
        }
        // Watson with n = 9 and 12 (MGH's other dimensions; issue 13 quotes
        // Dakota's 169 evaluations for n = 12), not among the decks.
        for (n, fstar) in [(9, 1.39976e-6), (12, 4.72238e-10)] {
            let mut p = problems().into_iter().find(|p| p.id == 20).unwrap();
            p.n = n;
            p.x0 = vec![0.0; n];
            p.fstar = vec![(fstar, 6)];
            let rep = minimize(&p, &p.x0, &Bounds::unbounded(n), s).unwrap();
            let f = 2.0 * rep.cost.unwrap();
            let ok = p.solved(f).is_some();
            let evals = rep.evaluations.total();
            writeln!(out, "{variant}\twatson-{n}\t{evals}\t{ok}\t{f:e}").unwrap();
        }
        for name in NAMES {
            let mut p = load(name);
            p.round16 = true;
            for start in 0..2 {
                let x0 = p.start(start + 1);
                let rep = minimize(&p, &x0, &Bounds::unbounded(x0.len()), s).unwrap();
                let l = p.min_lre(&rep.x);
                let f = 2.0 * rep.cost.unwrap();
                writeln!(
                    out,
                    "{variant}\tnist-{name}-{}\t{}\t{}\t{f:e}",
                    start + 1,
                    rep.evaluations.total(),
                    l >= 4.0
                )
                .unwrap();
            }
        }
    }
    std::fs::write(path, out).unwrap();
}

/// Debugging aid (ignored): `OPTIM_MGH=4` prints the iterations of one MGH
/// function with the tight deck settings.
#[test]
#[ignore]
fn trace_one() {
    let (p, x0): (Box<dyn crate::optim::Residuals>, Vec<f64>) =
        if let Ok(id) = std::env::var("OPTIM_MGH") {
            let id: usize = id.parse().unwrap();
            let mut p = problems().into_iter().find(|p| p.id == id).unwrap();
            if let Some(n) = std::env::var("OPTIM_MGH_N")
                .ok()
                .and_then(|v| v.parse().ok())
            {
                p.n = n;
                p.x0 = vec![0.0; n];
            }
            let x0 = p.x0.clone();
            (Box::new(p), x0)
        } else if let Ok(case) = std::env::var("OPTIM_NIST") {
            let (name, start) = case.split_once('/').unwrap();
            let name = NAMES.iter().find(|n| **n == name).unwrap();
            let start: usize = start.parse().unwrap();
            let mut p = load(name);
            p.round16 = true;
            let x0 = p.start(start);
            (Box::new(p), x0)
        } else {
            return;
        };
    let n = x0.len();
    let s = deck_tight();
    let mut obs = |r: &crate::optim::IterationRecord<'_>| {
        println!(
            "it {:3} f {:10.3e} lam {:9.2e} delta {:9.2e} rho {:6.3} evals {} x {:.5?}",
            r.iteration,
            2.0 * r.cost,
            r.lm_parameter,
            r.trust_radius,
            r.ratio,
            r.evaluations.total(),
            r.x
        );
    };
    let rep = crate::optim::Solver::new(s)
        .unwrap()
        .minimize(p.as_ref(), &x0, &Bounds::unbounded(n), &mut obs)
        .unwrap();
    println!("{:?} {:?} x {:?}", rep.termination, rep.evaluations, rep.x);
}
