//! Rasterising a scalar field given at scattered nodes, and the diverging colour map.
//!
//! Each pixel takes the value of its nearest node (nearest-node, i.e. Voronoi, fill) if that
//! node is closer than 0.75·a, where a is the median nearest-neighbour spacing of the nodes;
//! otherwise the pixel shows the background. On a triangular lattice of spacing a every point
//! inside the lattice is within a/√3 ≈ 0.577·a of a node (0.707·a on a square grid), so the
//! interior is filled without holes and the outline extends 0.75·a beyond the outer nodes.
//! Nearest-node queries use a uniform bucket grid with cells of about one node each, searched
//! ring by ring until no closer node can exist.

use super::model::Rgb;

/// Background of pixels that are not near any node.
pub(crate) const OUTSIDE: Rgb = Rgb(0xe4, 0xe4, 0xe4);

/// ColorBrewer "RdBu" (11 classes) reversed: dark blue (−L) … near white (0) … dark red (+L).
const DIVERGING: [Rgb; 11] = [
    Rgb(0x05, 0x30, 0x61),
    Rgb(0x21, 0x66, 0xac),
    Rgb(0x43, 0x93, 0xc3),
    Rgb(0x92, 0xc5, 0xde),
    Rgb(0xd1, 0xe5, 0xf0),
    Rgb(0xf7, 0xf7, 0xf7),
    Rgb(0xfd, 0xdb, 0xc7),
    Rgb(0xf4, 0xa5, 0x82),
    Rgb(0xd6, 0x60, 0x4d),
    Rgb(0xb2, 0x18, 0x2b),
    Rgb(0x67, 0x00, 0x1f),
];

/// Colour of `v` on the symmetric map over [−limit, limit] (limit > 0); values beyond saturate,
/// non-finite values get the background colour.
pub(crate) fn diverging(v: f64, limit: f64) -> Rgb {
    if !v.is_finite() || limit.is_nan() || limit <= 0.0 {
        return OUTSIDE;
    }
    // s ∈ [0, 1]: 0 ↔ −limit, 0.5 ↔ 0, 1 ↔ +limit.
    let s = (0.5 + 0.5 * v / limit).clamp(0.0, 1.0);
    let x = s * (DIVERGING.len() - 1) as f64;
    let i = (x.floor() as usize).min(DIVERGING.len() - 2);
    let f = x - i as f64;
    let (a, b) = (DIVERGING[i], DIVERGING[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The colour limit of the snapshot figures (Fig. 9, Fig. 13 and `mlsm plot`): the 99th
/// percentile of |value| over the nodes farther than `exclude_mm` from `centre`, pooled over
/// all `fields` (each given at the nodes `x`, `y`), so that the prescribed source node and the
/// surface wave close to it do not wash out the body waves; 1e-6 when that percentile is 0
/// (an all-zero field still gets a valid scale).
pub fn robust_colour_limit(
    x: &[f64],
    y: &[f64],
    fields: &[&[f64]],
    centre: (f64, f64),
    exclude_mm: f64,
) -> f64 {
    let mut vals = Vec::new();
    for f in fields {
        for ((px, py), v) in x.iter().zip(y).zip(f.iter()) {
            if (px - centre.0).hypot(py - centre.1) > exclude_mm {
                vals.push(v.abs());
            }
        }
    }
    vals.sort_by(f64::total_cmp);
    let lim = vals.get(vals.len() * 99 / 100).copied().unwrap_or(0.0);
    if lim > 0.0 {
        lim
    } else {
        1e-6
    }
}

/// Finite nodes with a bucket grid for nearest-node queries.
pub(crate) struct NodeIndex {
    xs: Vec<f64>,
    ys: Vec<f64>,
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    /// Start of each cell's node list in `order` (length nx·ny + 1).
    starts: Vec<usize>,
    /// Node indices sorted by cell.
    order: Vec<usize>,
}

impl NodeIndex {
    /// Build the index over the given finite nodes (at least one).
    pub fn new(xs: Vec<f64>, ys: Vec<f64>) -> Self {
        let n = xs.len().max(1);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (x, y) in xs.iter().zip(&ys) {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        if xs.is_empty() {
            (x0, x1, y0, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let w = x1 - x0;
        let h = y1 - y0;
        let ext = w.max(h);
        // Cells of about one node each; degenerate boxes (a line, a point) are widened so that
        // the grid never exceeds ~4n + 64 cells along an axis.
        let cap = (4 * n + 64) as f64;
        let mut cell = if w > 0.0 && h > 0.0 {
            (w * h / n as f64).sqrt()
        } else {
            ext / n as f64
        };
        cell = cell.max(w / cap).max(h / cap);
        if !(cell.is_finite() && cell > 0.0) {
            cell = if ext.is_finite() && ext > 0.0 {
                ext
            } else {
                1.0
            };
        }
        let nx = ((w / cell).floor() as usize)
            .saturating_add(1)
            .min(cap as usize);
        let ny = ((h / cell).floor() as usize)
            .saturating_add(1)
            .min(cap as usize);
        // Too many cells in total (e.g. nodes on an L shape): coarsen.
        let (nx, ny, cell) = if nx.saturating_mul(ny) > 8 * n + 256 {
            let c = (w * h / (4 * n) as f64).sqrt().max(cell);
            (
                ((w / c).floor() as usize + 1).min(cap as usize),
                ((h / c).floor() as usize + 1).min(cap as usize),
                c,
            )
        } else {
            (nx, ny, cell)
        };
        let mut counts = vec![0usize; nx * ny + 1];
        let cells: Vec<usize> = xs
            .iter()
            .zip(&ys)
            .map(|(x, y)| {
                let i = (((x - x0) / cell) as usize).min(nx - 1);
                let j = (((y - y0) / cell) as usize).min(ny - 1);
                j * nx + i
            })
            .collect();
        for &c in &cells {
            counts[c + 1] += 1;
        }
        for k in 1..counts.len() {
            counts[k] += counts[k - 1];
        }
        let starts = counts.clone();
        let mut fill = counts;
        let mut order = vec![0usize; cells.len()];
        for (node, &c) in cells.iter().enumerate() {
            order[fill[c]] = node;
            fill[c] += 1;
        }
        Self {
            xs,
            ys,
            x0,
            y0,
            cell,
            nx,
            ny,
            starts,
            order,
        }
    }

    /// The nearest node to (x, y) other than `skip`, with its distance, searching no farther
    /// than `max_dist` (mm); `None` if there is none within it.
    pub fn nearest(
        &self,
        x: f64,
        y: f64,
        max_dist: f64,
        skip: Option<usize>,
    ) -> Option<(usize, f64)> {
        let fi = ((x - self.x0) / self.cell).floor();
        let fj = ((y - self.y0) / self.cell).floor();
        if !(fi.is_finite() && fj.is_finite()) {
            return None;
        }
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        // Clamp far-away query cells to one ring outside the grid; distances stay exact.
        let ci = (fi.clamp(-1.0, nx as f64)) as i64;
        let cj = (fj.clamp(-1.0, ny as f64)) as i64;
        // In f64 first: an infinite search radius saturates instead of overflowing.
        let max_ring = ((max_dist / self.cell).ceil() + 1.0).min((nx.max(ny) + 2) as f64) as i64;
        let max_ring = max_ring.max(1);
        let mut best: Option<(usize, f64)> = None;
        for r in 0..=max_ring {
            for j in (cj - r)..=(cj + r) {
                if j < 0 || j >= ny {
                    continue;
                }
                let edge_row = j == cj - r || j == cj + r;
                let mut i = ci - r;
                while i <= ci + r {
                    if i >= 0 && i < nx {
                        let c = (j * nx + i) as usize;
                        let (s, e) = (self.starts[c], self.starts[c + 1]);
                        for &node in &self.order[s..e] {
                            if Some(node) == skip {
                                continue;
                            }
                            let d = (self.xs[node] - x).hypot(self.ys[node] - y);
                            if d <= max_dist && best.is_none_or(|(_, bd)| d < bd) {
                                best = Some((node, d));
                            }
                        }
                    }
                    // Interior rows of the ring: only the two edge cells.
                    i += if edge_row || r == 0 { 1 } else { 2 * r };
                }
            }
            // Every node beyond ring r is farther than r·cell from the query cell's bounds.
            if let Some((_, bd)) = best {
                if bd <= r as f64 * self.cell {
                    break;
                }
            }
        }
        best
    }

    /// Median nearest-neighbour spacing (mm) over up to 2000 evenly strided nodes; `None` for a
    /// single node.
    pub fn typical_spacing(&self) -> Option<f64> {
        let n = self.xs.len();
        if n < 2 {
            return None;
        }
        let stride = n.div_ceil(2000).max(1);
        let mut d: Vec<f64> = (0..n)
            .step_by(stride)
            .filter_map(|k| {
                self.nearest(self.xs[k], self.ys[k], f64::INFINITY, Some(k))
                    .map(|(_, dist)| dist)
            })
            .filter(|v| *v > 0.0)
            .collect();
        if d.is_empty() {
            return None;
        }
        d.sort_by(f64::total_cmp);
        d.get(d.len() / 2).copied()
    }
}

/// A raster of `w` × `h` pixels (RGB, rows top to bottom) covering the data rectangle
/// [x_lo, x_hi] × [y_lo, y_hi] (mm), sampled at pixel centres.
#[allow(clippy::too_many_arguments)]
pub(crate) fn rasterize(
    index: &NodeIndex,
    values: &[f64],
    limit: f64,
    cutoff: f64,
    (x_lo, x_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
    w: usize,
    h: usize,
) -> Vec<u8> {
    let mut out = Vec::with_capacity(w * h * 3);
    for j in 0..h {
        let y = y_hi - (j as f64 + 0.5) / h as f64 * (y_hi - y_lo);
        for i in 0..w {
            let x = x_lo + (i as f64 + 0.5) / w as f64 * (x_hi - x_lo);
            let c = match index.nearest(x, y, cutoff, None) {
                Some((node, _)) => values.get(node).map_or(OUTSIDE, |v| diverging(*v, limit)),
                None => OUTSIDE,
            };
            out.extend_from_slice(&[c.0, c.1, c.2]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangular lattice of spacing `a` (mm) on the half disc y ≥ 0, x² + y² ≤ r².
    fn half_disc(a: f64, r: f64) -> (Vec<f64>, Vec<f64>) {
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        let rows = (r / (a * 3f64.sqrt() / 2.0)) as i64;
        for j in 0..=rows {
            let y = j as f64 * a * 3f64.sqrt() / 2.0;
            let off = if j % 2 == 0 { 0.0 } else { 0.5 * a };
            let n = (r / a) as i64 + 1;
            for i in -n..=n {
                let x = i as f64 * a + off;
                if x * x + y * y <= r * r {
                    xs.push(x);
                    ys.push(y);
                }
            }
        }
        (xs, ys)
    }

    #[test]
    fn colour_map_ends_and_centre() {
        assert_eq!(diverging(0.0, 1.0), DIVERGING[5]);
        assert_eq!(diverging(-1.0, 1.0), DIVERGING[0]);
        assert_eq!(diverging(1.0, 1.0), DIVERGING[10]);
        // Saturation beyond the limit, and the map is symmetric in index: −0.4 ↔ class 3.
        assert_eq!(diverging(7.0, 1.0), DIVERGING[10]);
        assert_eq!(diverging(-0.4, 1.0), DIVERGING[3]);
        assert_eq!(diverging(f64::NAN, 1.0), OUTSIDE);
    }

    #[test]
    fn nearest_matches_brute_force() {
        let (xs, ys) = half_disc(0.1, 2.0);
        let idx = NodeIndex::new(xs.clone(), ys.clone());
        // Query points inside, on and far outside the half disc (deterministic pseudo-grid).
        for q in 0..400 {
            let qx = -3.0 + 6.0 * ((q * 37 % 400) as f64 / 400.0);
            let qy = -1.0 + 4.0 * ((q * 91 % 400) as f64 / 400.0);
            let brute = xs
                .iter()
                .zip(&ys)
                .map(|(x, y)| (x - qx).hypot(y - qy))
                .fold(f64::INFINITY, f64::min);
            let got = idx.nearest(qx, qy, f64::INFINITY, None).map(|(_, d)| d);
            assert_eq!(got, Some(brute), "query ({qx}, {qy})");
        }
    }

    #[test]
    fn spacing_of_a_triangular_lattice() {
        // Every node's nearest neighbour is at exactly a = 0.1 mm (up to rounding of x, y).
        let (xs, ys) = half_disc(0.1, 2.0);
        let s = NodeIndex::new(xs, ys).typical_spacing().unwrap_or(0.0);
        assert!((s - 0.1).abs() < 1e-12, "spacing {s}");
    }

    #[test]
    fn degenerate_node_sets() {
        // All nodes on a line, and a single node: index builds, queries terminate.
        let xs: Vec<f64> = (0..1000).map(|i| i as f64 * 0.01).collect();
        let idx = NodeIndex::new(xs.clone(), vec![0.0; 1000]);
        assert!((idx.typical_spacing().unwrap_or(0.0) - 0.01).abs() < 1e-12);
        assert_eq!(idx.nearest(5.004, 1.0, 0.5, None).map(|(n, _)| n), None);
        assert_eq!(
            idx.nearest(5.004, 0.0, 0.5, None).map(|(n, _)| n),
            Some(500)
        );
        let one = NodeIndex::new(vec![3.0], vec![4.0]);
        assert_eq!(one.typical_spacing(), None);
        assert_eq!(one.nearest(0.0, 0.0, 10.0, None), Some((0, 5.0)));
    }

    #[test]
    fn raster_fills_the_half_disc_interior() {
        // 2 mm half disc on a 100 × 50 px raster of [−2, 2] × [0, 2] (0.04 mm/px). Cutoff 0.075
        // mm. A pixel centre is inside the disc ⇒ coloured; farther than 0.1 mm outside ⇒
        // background.
        let (xs, ys) = half_disc(0.1, 2.0);
        let vals = vec![1.0; xs.len()];
        let idx = NodeIndex::new(xs, ys);
        let img = rasterize(&idx, &vals, 1.0, 0.075, (-2.0, 2.0), (0.0, 2.0), 100, 50);
        for j in 0..50 {
            for i in 0..100 {
                let x = -2.0 + (i as f64 + 0.5) * 0.04;
                let y = 2.0 - (j as f64 + 0.5) * 0.04;
                let k = 3 * (j * 100 + i);
                let px = Rgb(img[k], img[k + 1], img[k + 2]);
                let r = x.hypot(y);
                if r < 1.95 {
                    assert_eq!(px, DIVERGING[10], "pixel ({i}, {j}) at r = {r}");
                } else if r > 2.1 {
                    assert_eq!(px, OUTSIDE, "pixel ({i}, {j}) at r = {r}");
                }
            }
        }
    }
}
