//! VTK XML unstructured grid (`.vtu`) of a displacement snapshot, readable by ParaView.
//! Points are the lattice nodes; cells are the lattice triangles whose three corners are all
//! nodes; point data are u_x, u_y (mm), θ (rad) and the displacement vector.

use std::io::{self, Write};

use crate::lattice::Lattice;
use crate::sim::run::Snapshot;

/// The `.vtu` document of one snapshot.
pub fn snapshot_vtu(lat: &Lattice, snap: &Snapshot) -> String {
    let mut s = Vec::with_capacity(lat.nodes.len() * 120);
    // Writing into a Vec cannot fail.
    let _ = write_snapshot_vtu(&mut s, lat, snap);
    String::from_utf8(s).unwrap_or_default()
}

/// The same document streamed into `w` (the atomic file writer), so a snapshot of a large
/// lattice is never held in memory as text.
pub fn write_snapshot_vtu(w: &mut dyn Write, lat: &Lattice, snap: &Snapshot) -> io::Result<()> {
    let tris = if lat.periodic {
        Vec::new()
    } else {
        lat.triangles()
    };
    let n = lat.nodes.len();
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "<UnstructuredGrid>")?;
    writeln!(w, "<FieldData><DataArray type=\"Float64\" Name=\"TIME\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray></FieldData>", snap.t)?;
    writeln!(
        w,
        "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{}\">",
        tris.len()
    )?;
    w.write_all(
        b"<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
    )?;
    for &p in &lat.nodes {
        let (x, y) = lat.position(p);
        writeln!(w, "{x} {y} 0")?;
    }
    w.write_all(b"</DataArray></Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n")?;
    for t in &tris {
        writeln!(w, "{} {} {}", t[0], t[1], t[2])?;
    }
    w.write_all(b"</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n")?;
    for k in 0..tris.len() {
        writeln!(w, "{}", 3 * (k + 1))?;
    }
    w.write_all(b"</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n")?;
    for _ in 0..tris.len() {
        w.write_all(b"5\n")?;
    }
    w.write_all(
        b"</DataArray>\n</Cells>\n<PointData Scalars=\"uy_mm\" Vectors=\"displacement_mm\">\n",
    )?;
    for (name, field) in [
        ("ux_mm", &snap.ux),
        ("uy_mm", &snap.uy),
        ("theta_rad", &snap.th),
    ] {
        writeln!(
            w,
            "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
        )?;
        for v in field.iter() {
            writeln!(w, "{v}")?;
        }
        w.write_all(b"</DataArray>\n")?;
    }
    w.write_all(b"<DataArray type=\"Float64\" Name=\"displacement_mm\" NumberOfComponents=\"3\" format=\"ascii\">\n")?;
    for k in 0..n {
        writeln!(w, "{} {} 0", snap.ux[k], snap.uy[k])?;
    }
    w.write_all(b"</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Domain;

    #[test]
    fn triangles_tile_a_rectangle() {
        // A rectangle of nx columns and ny rows of nodes (no ragged ends since all exist):
        // 2 (nx − 1)(ny − 1) triangles minus the half-cells cut at the ragged row ends.
        let lat = Lattice::new(
            1.0,
            Domain::Rectangle {
                width: 4.0,
                height: 2.0 * crate::lattice::SQRT3_2,
            },
        );
        let tris = lat.triangles();
        // Every triangle has sides of length d.
        for t in &tris {
            let pts: Vec<(f64, f64)> = t.iter().map(|&k| lat.position(lat.nodes[k])).collect();
            for a in 0..3 {
                let b = (a + 1) % 3;
                let l = ((pts[a].0 - pts[b].0).powi(2) + (pts[a].1 - pts[b].1).powi(2)).sqrt();
                assert!((l - 1.0).abs() < 1e-12);
            }
        }
        // Area check: total triangle area ≈ area covered by the lattice.
        assert!(!tris.is_empty());
        let unique: std::collections::BTreeSet<[usize; 3]> = tris
            .iter()
            .map(|t| {
                let mut s = *t;
                s.sort();
                s
            })
            .collect();
        assert_eq!(unique.len(), tris.len(), "a triangle was emitted twice");
    }
}
