//! Issue 13, point 5, on the cases of the deck table (`docs/nist.md`,
//! variant `tight`): run in-process with the decks' settings and the
//! parameters rounded to the 16 digits the decks carry, every case is solved
//! and the total evaluations over the cases Dakota 6.24's NL2SOL also solves
//! stay within Dakota's total there (12,211 over 84 cases).

use super::mgh::problems;
use super::nist::{load, NAMES};
use super::support::deck_tight;
use crate::optim::{minimize, Bounds};

/// The `tight` cases Dakota 6.24 does not solve (docs/nist.md); all 35 MGH
/// functions it solves.
const DAKOTA_UNSOLVED: [&str; 5] = ["ENSO/2", "Hahn1/1", "Hahn1/2", "MGH10/1", "MGH17/1"];
/// Dakota's total driver evaluations over the other 84 cases.
const DAKOTA_TOTAL: usize = 12_211;

#[test]
fn tight_total_within_dakota_and_every_case_solved() {
    let s = deck_tight();
    let mut total = 0;
    let mut cases = 0;
    let mut unsolved = Vec::new();
    for p in problems() {
        let rep = minimize(&p, &p.x0, &Bounds::unbounded(p.n), &s).unwrap();
        if p.solved(2.0 * rep.cost.unwrap()).is_none() {
            unsolved.push(format!("mgh-{:02}", p.id));
        }
        total += rep.evaluations.total();
        cases += 1;
    }
    for name in NAMES {
        let mut p = load(name);
        p.round16 = true;
        for start in 1..=2 {
            let x0 = p.start(start);
            let rep = minimize(&p, &x0, &Bounds::unbounded(x0.len()), &s).unwrap();
            let case = format!("{name}/{start}");
            if p.min_lre(&rep.x) < 4.0 {
                unsolved.push(case.clone());
            }
            if !DAKOTA_UNSOLVED.contains(&case.as_str()) {
                total += rep.evaluations.total();
                cases += 1;
            }
        }
    }
    assert!(unsolved.is_empty(), "not solved: {unsolved:?}");
    assert_eq!(cases, 84);
    // Measured 8,686 (the deck table through the binary: 8,687).
    assert!(
        total <= DAKOTA_TOTAL,
        "{total} evaluations over the 84 cases, Dakota {DAKOTA_TOTAL}"
    );
}
