//! Unit tests of the analysis layer (settings, receiver groups). The physics acceptance
//! tests on real runs are in `tests/analysis.rs`.

use super::*;
use crate::config;

const BASE: &str = r#"
version = 1
[lattice]
domain = "half-disc"
spacing = 0.2
radius = 6.0
density = 8970.0
inertia_ratio = 1.0
normal_stiffness = 77890.0
stiffness_ratio = 0.2
[time]
duration = 1.0
[source]
frequency = 1.0
period = 1.0
delay = 1.0
[receivers]
surface = { start = 0.0, stop = 4.0, step = 1.0 }
"#;

fn setup(extra: &str) -> Setup {
    config::load(&format!("{BASE}{extra}"), "test", &[]).unwrap()
}

#[test]
fn auto_group_prefers_buried_receivers_and_counts_are_known_before_the_run() {
    // Surface line 0..4 mm (s00 at the source is below min_distance = 1 mm): 4 analysed.
    let s = setup("points = [[1.0, -2.0]]\n");
    let st = AnalysisSettings::default();
    let (planned, group) = plan(&s, &s.receivers, &st).unwrap();
    assert_eq!(
        group,
        ReceiverGroup::Surface,
        "one buried receiver is not enough"
    );
    assert_eq!(planned.len(), 5);
    assert_eq!(responses::receiver_counts(&s, &st), (4, 4));
    let s = setup("points = [[1.0, -2.0], [1.5, -3.0], [1.5, 0.0]]\n");
    let (planned, group) = plan(&s, &s.receivers, &st).unwrap();
    assert_eq!(group, ReceiverGroup::Buried);
    // A point placed on the surface row is a surface receiver, whatever list it came from.
    let on_surface = planned
        .iter()
        .find(|p| s.receivers[p.index].id == "p02")
        .unwrap();
    assert_eq!(on_surface.kind, ReceiverKind::Surface);
    assert_eq!(responses::receiver_counts(&s, &st), (2, 5));
    let all = AnalysisSettings {
        ps_receivers: ReceiverGroup::All,
        ..AnalysisSettings::default()
    };
    assert_eq!(responses::receiver_counts(&s, &all), (7, 5));
}
