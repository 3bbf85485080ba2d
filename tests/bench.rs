//! `mlsm bench --plot-scaling`: the scaling figure from the CSV of `scripts/bench-scaling`.

mod common;

use common::{mlsm, text};

const CSV: &str = "kernel,threads,radius_d,nodes,steps,node_steps_per_s,simd
c,1,125,28467,100,2.3e8,
mlsm,1,125,28467,100,2.9e8,avx2
c,2,125,28467,100,4.3e8,
mlsm,2,125,28467,100,4.8e8,avx2
c,1,250,113591,100,2.4e8,
mlsm,1,250,113591,100,2.5e8,avx2
c,2,250,113591,100,4.6e8,
mlsm,2,250,113591,100,4.4e8,avx2
";

#[test]
fn plot_scaling_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("scaling.csv");
    std::fs::write(&csv, CSV).unwrap();
    let png = dir.path().join("scaling.png");
    let o = mlsm()
        .args(["bench", "--plot-scaling"])
        .arg(&csv)
        .arg("-o")
        .arg(&png)
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
}

#[test]
fn plot_scaling_names_the_bad_record() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    std::fs::write(&csv, CSV.replace("mlsm,2,250", "fortran,2,250")).unwrap();
    let o = mlsm()
        .args(["bench", "--plot-scaling"])
        .arg(&csv)
        .arg("-o")
        .arg(dir.path().join("x.png"))
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.csv") && err.contains("record 8"), "{err}");
    assert!(err.contains("\"c\" and \"mlsm\""), "{err}");
    assert!(!dir.path().join("x.png").exists());
    // No -o: refused by the argument parser's rule or ours, never a panic.
    let o = mlsm()
        .args(["bench", "--plot-scaling"])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o).1);
}
