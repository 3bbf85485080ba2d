//! Regular triangular lattice: geometry and topology, built once.
//!
//! Nodes sit on rows `j` (y increasing with `j`, spacing `h = √3 d / 2`). Every other row is
//! shifted by `d/2`, so each node has six neighbours along 0°, 60°, …, 300° (paper Fig. 3,
//! docs/physics.md "Lattice"). Storage is a padded rectangular grid in structure-of-arrays form: node
//! `(i, j)` lives at index `(j + 1) * stride + (i + 1)` with one ghost column on each side and one
//! ghost row below and above. Ghosts and grid points outside the domain never move (their
//! displacement stays zero) and carry no bonds, so the force kernel can read any neighbour
//! without bounds checks. For a periodic box the ghosts are filled with wrapped copies after each
//! step.
//!
//! Units: lengths in mm.

use std::f64::consts::FRAC_PI_3;

/// √3/2, the row spacing in units of d.
pub const SQRT3_2: f64 = 0.866_025_403_784_438_6;

/// The six bond directions, in the order used by masks and the force kernel.
/// Direction `b` points along angle `b · 60°`.
pub const DIRECTIONS: [(f64, f64); 6] = [
    (1.0, 0.0),
    (0.5, SQRT3_2),
    (-0.5, SQRT3_2),
    (-1.0, 0.0),
    (-0.5, -SQRT3_2),
    (0.5, -SQRT3_2),
];

/// Bit mask with all six bonds present.
pub const FULL_MASK: u8 = 0x3f;

/// The shape of the simulated piece.
#[derive(Debug, Clone, PartialEq)]
pub enum Domain {
    /// The paper's half-disc (Fig. 3): radius in mm, flat free surface at y = 0 on top,
    /// the source node at the origin.
    HalfDisc { radius: f64 },
    /// A rectangle of width × height (mm); its top edge (y = 0) is the free surface and the
    /// source sits at its centre, x = 0.
    Rectangle { width: f64, height: f64 },
    /// A periodic box of `nx` columns and `ny` rows (`ny` even); for verification.
    Periodic { nx: usize, ny: usize },
}

/// Condition on the edges other than the flat free surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EdgeCondition {
    /// Bonds simply end: traction-free.
    Free,
    /// The outermost layer of nodes is held at zero displacement and rotation.
    Fixed,
    /// A sponge layer: a viscous damping `γ(δ) = γ_max (1 − δ/W)²` on all degrees of freedom,
    /// where δ is the distance from the outer edge; `width` W in mm, `strength` γ_max in 1/µs.
    /// The outer edge itself is free.
    Absorbing { width: f64, strength: f64 },
}

/// An immutable lattice: positions, which grid points are nodes, and which bonds exist.
#[derive(Debug, Clone)]
pub struct Lattice {
    /// Lattice spacing d (mm).
    pub d: f64,
    /// Columns and rows of real (non-ghost) grid points.
    pub nx: usize,
    pub ny: usize,
    /// Row stride of the padded grid (`nx + 2`).
    pub stride: usize,
    /// Position of grid point (0, 0) (mm).
    x0: f64,
    y0: f64,
    /// Row `j` is shifted by d/2 when `(j + parity) % 2 == 1`.
    parity: usize,
    /// Periodic wrap in both directions.
    pub periodic: bool,
    /// Per padded index: bit `b` set when the bond in direction `b` exists; 0 for non-nodes.
    pub mask: Vec<u8>,
    /// Per padded index: whether a node exists there.
    pub exists: Vec<bool>,
    /// Padded indices of all nodes, row-major.
    pub nodes: Vec<usize>,
    /// Row of the free surface (the top row), if the domain has one.
    pub surface_row: Option<usize>,
    /// The domain it was built for.
    pub domain: Domain,
}

/// Relative tolerance used when deciding whether a grid point lies inside the domain, so that
/// nodes exactly on the boundary (for example at x = ±R on the surface) are included.
const INSIDE_TOL: f64 = 1e-9;

impl Lattice {
    /// Build the lattice of spacing `d` (mm) on `domain`. Validation of the numbers (d > 0,
    /// R ≥ a few d, …) is the caller's job; this function assumes sane inputs.
    pub fn new(d: f64, domain: Domain) -> Lattice {
        let h = d * SQRT3_2;
        let (nx, ny, x0, y0, parity, periodic, surface_row) = match domain {
            Domain::HalfDisc { radius } => {
                let top = (radius / h + INSIDE_TOL).floor() as usize;
                let half = (radius / d + INSIDE_TOL).floor() as usize;
                let ny = top + 1;
                // The top row (j = top) must be unshifted so that a node sits at x = 0.
                (
                    2 * half + 1,
                    ny,
                    -(half as f64) * d,
                    -(top as f64) * h,
                    top % 2,
                    false,
                    Some(top),
                )
            }
            Domain::Rectangle { width, height } => {
                let top = (height / h + INSIDE_TOL).floor() as usize;
                let half = (0.5 * width / d + INSIDE_TOL).floor() as usize;
                (
                    2 * half + 1,
                    top + 1,
                    -(half as f64) * d,
                    -(top as f64) * h,
                    top % 2,
                    false,
                    Some(top),
                )
            }
            Domain::Periodic { nx, ny } => (nx, ny, 0.0, 0.0, 0, true, None),
        };
        let stride = nx + 2;
        let total = stride * (ny + 2);
        let mut lat = Lattice {
            d,
            nx,
            ny,
            stride,
            x0,
            y0,
            parity,
            periodic,
            mask: vec![0; total],
            exists: vec![false; total],
            nodes: Vec::new(),
            surface_row,
            domain: domain.clone(),
        };
        lat.nodes.reserve(nx * ny);
        // Row by row, with the positions of `position` (the same expressions, so the same bits)
        // and the neighbour offsets of the row's shift: no index division per node.
        for j in 0..ny {
            let (shift, y) = lat.row_frame(j as isize);
            for i in 0..nx {
                let p = lat.index(i, j);
                let x = x0 + i as f64 * d + shift;
                let inside = match domain {
                    Domain::HalfDisc { radius } => {
                        x * x + y * y <= radius * radius * (1.0 + INSIDE_TOL)
                            && x.abs() <= radius * (1.0 + INSIDE_TOL)
                    }
                    Domain::Rectangle { width, .. } => x.abs() <= 0.5 * width * (1.0 + INSIDE_TOL),
                    Domain::Periodic { .. } => true,
                };
                if inside {
                    lat.exists[p] = true;
                    lat.nodes.push(p);
                }
            }
        }
        // Bond b is present where the neighbour in direction b exists: per row, six shifted
        // copies of `exists` or'ed together, branch-free (the compiler vectorises it).
        let offsets = [lat.offsets(false), lat.offsets(true)];
        for j in 0..ny {
            let off = &offsets[lat.row_shifted(j as isize) as usize];
            let first = lat.index(0, j);
            let ex = &lat.exists;
            let shifted = off.map(|o| &ex[(first as isize + o) as usize..][..nx]);
            let own = &ex[first..first + nx];
            for (i, m) in lat.mask[first..first + nx].iter_mut().enumerate() {
                let mut bits = 0u8;
                for (b, row) in shifted.iter().enumerate() {
                    bits |= ((row[i] || lat.periodic) as u8) << b;
                }
                *m = bits * own[i] as u8;
            }
        }
        lat
    }

    /// Row spacing h = √3 d / 2 (mm).
    pub fn row_spacing(&self) -> f64 {
        self.d * SQRT3_2
    }

    /// Padded index of grid point (i, j).
    #[inline]
    pub fn index(&self, i: usize, j: usize) -> usize {
        (j + 1) * self.stride + (i + 1)
    }

    /// Grid coordinates (i, j) of a padded index; ghosts give i or j outside the real range.
    #[inline]
    pub fn coords(&self, p: usize) -> (isize, isize) {
        (
            (p % self.stride) as isize - 1,
            (p / self.stride) as isize - 1,
        )
    }

    /// Whether row `j` (may be −1 or ny for ghosts) is shifted by d/2.
    #[inline]
    pub fn row_shifted(&self, j: isize) -> bool {
        (j + self.parity as isize).rem_euclid(2) == 1
    }

    /// Position (mm) of a padded index.
    pub fn position(&self, p: usize) -> (f64, f64) {
        let (i, j) = self.coords(p);
        let (shift, y) = self.row_frame(j);
        (self.x0 + i as f64 * self.d + shift, y)
    }

    /// Row `j`'s shift (mm, 0 or d/2) and height y (mm): node i of the row is at
    /// x = x0 + i d + shift. Every position in this module is computed from it.
    #[inline]
    fn row_frame(&self, j: isize) -> (f64, f64) {
        let shift = if self.row_shifted(j) {
            0.5 * self.d
        } else {
            0.0
        };
        (shift, self.y0 + j as f64 * self.row_spacing())
    }

    /// Every node with its position (mm), in index order: the values of [`Lattice::position`],
    /// row by row without an index division per node.
    pub fn nodes_with_positions(&self) -> impl Iterator<Item = (usize, f64, f64)> + '_ {
        (0..self.ny).flat_map(move |j| self.row_nodes(j))
    }

    /// The nodes of row `j` (0 ≤ j < ny) with their positions, as [`Lattice::nodes_with_positions`].
    pub fn row_nodes(&self, j: usize) -> impl Iterator<Item = (usize, f64, f64)> + '_ {
        let (shift, y) = self.row_frame(j as isize);
        let first = self.index(0, j);
        (0..self.nx).filter_map(move |i| {
            let p = first + i;
            self.exists[p].then_some((p, self.x0 + i as f64 * self.d + shift, y))
        })
    }

    /// Offsets (in padded index units) to the six neighbours of a node in a row of the given
    /// shift, in direction order.
    #[inline]
    pub fn offsets(&self, shifted: bool) -> [isize; 6] {
        let s = self.stride as isize;
        if shifted {
            [1, s + 1, s, -1, -s, -s + 1]
        } else {
            [1, s, s - 1, -1, -s - 1, -s]
        }
    }

    /// Padded index of the neighbour of `p` in direction `b` (may be a ghost).
    #[inline]
    pub fn neighbour(&self, p: usize, b: usize) -> usize {
        let (_, j) = self.coords(p);
        (p as isize + self.offsets(self.row_shifted(j))[b]) as usize
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of bonds (each counted once).
    pub fn bond_count(&self) -> usize {
        self.nodes
            .iter()
            .map(|&p| (self.mask[p] & 0b111).count_ones() as usize)
            .sum()
    }

    /// Whether the node at `p` has all six bonds.
    pub fn is_interior(&self, p: usize) -> bool {
        self.mask[p] == FULL_MASK
    }

    /// Nodes on the outer (non-surface) boundary: nodes missing a bond, outside the surface row.
    pub fn outer_boundary(&self) -> Vec<usize> {
        self.nodes
            .iter()
            .copied()
            .filter(|&p| {
                let (_, j) = self.coords(p);
                self.mask[p] != FULL_MASK && Some(j as usize) != self.surface_row
            })
            .collect()
    }

    /// Distance (mm) from a point to the outer (non-surface) edge of the domain; `None` for a
    /// periodic box.
    pub fn distance_to_outer_edge(&self, x: f64, y: f64) -> Option<f64> {
        match self.domain {
            Domain::HalfDisc { radius } => Some(radius - (x * x + y * y).sqrt()),
            Domain::Rectangle { width, height } => {
                Some((0.5 * width - x.abs()).min(y + height).max(0.0))
            }
            Domain::Periodic { .. } => None,
        }
    }

    /// The node nearest to (x, y) (mm), or `None` when no node lies within d/√3 (the farthest any
    /// point inside the lattice can be from its nearest node).
    pub fn nearest_node(&self, x: f64, y: f64) -> Option<usize> {
        let h = self.row_spacing();
        let jf = (y - self.y0) / h;
        let mut best: Option<(f64, usize)> = None;
        let jc = jf.round() as isize;
        for j in (jc - 1)..=(jc + 1) {
            if j < 0 || j >= self.ny as isize {
                continue;
            }
            let shift = if self.row_shifted(j) {
                0.5 * self.d
            } else {
                0.0
            };
            let ic = ((x - self.x0 - shift) / self.d).round() as isize;
            for i in (ic - 1)..=(ic + 1) {
                if i < 0 || i >= self.nx as isize {
                    continue;
                }
                let p = self.index(i as usize, j as usize);
                if !self.exists[p] {
                    continue;
                }
                let (px, py) = self.position(p);
                let r2 = (px - x).powi(2) + (py - y).powi(2);
                if best.is_none_or(|(b, _)| r2 < b) {
                    best = Some((r2, p));
                }
            }
        }
        // No point of the plane is farther than d/√3 (a triangle's circumradius) from a node.
        best.filter(|(r2, _)| r2.sqrt() <= self.d / 3f64.sqrt() * (1.0 + 1e-9))
            .map(|(_, p)| p)
    }

    /// The lattice triangles whose corners and sides all exist, as triples of node numbers
    /// (positions in `self.nodes`), counter-clockwise. Empty for a periodic box.
    pub fn triangles(&self) -> Vec<[usize; 3]> {
        let lat = self;
        let mut number = vec![usize::MAX; lat.exists.len()];
        for (k, &p) in lat.nodes.iter().enumerate() {
            number[p] = k;
        }
        let mut tris = Vec::new();
        for &p in &lat.nodes {
            // Upward triangle (p, E, NE) and downward-right triangle (p, NE, NW)… each triangle is
            // emitted once by its lower-left corner: (p, p+E, p+NE) and (p, p+NE, p+NW).
            let m = lat.mask[p];
            if m & 0b011 == 0b011 {
                let (e, ne) = (lat.neighbour(p, 0), lat.neighbour(p, 1));
                if lat.mask[e] & (1 << 2) != 0 {
                    tris.push([number[p], number[e], number[ne]]);
                }
            }
            if m & 0b110 == 0b110 {
                let (ne, nw) = (lat.neighbour(p, 1), lat.neighbour(p, 2));
                if lat.mask[nw] & 1 != 0 {
                    tris.push([number[p], number[ne], number[nw]]);
                }
            }
        }
        tris.retain(|t| t.iter().all(|&k| k != usize::MAX));
        tris
    }

    /// The bond angle of direction `b` in radians.
    pub fn direction_angle(b: usize) -> f64 {
        b as f64 * FRAC_PI_3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The row-wise construction agrees with the per-node definitions: a node exists exactly
    /// where its `position` is inside the domain, and bond b is present exactly where
    /// `neighbour(p, b)` exists.
    #[test]
    fn construction_matches_position_and_neighbour() {
        for domain in [
            Domain::HalfDisc { radius: 3.3 },
            Domain::Rectangle {
                width: 2.0,
                height: 1.3,
            },
            Domain::Periodic { nx: 6, ny: 4 },
        ] {
            let lat = Lattice::new(0.1, domain.clone());
            for j in 0..lat.ny {
                for i in 0..lat.nx {
                    let p = lat.index(i, j);
                    let (x, y) = lat.position(p);
                    let inside = match domain {
                        Domain::HalfDisc { radius } => {
                            x * x + y * y <= radius * radius * (1.0 + INSIDE_TOL)
                                && x.abs() <= radius * (1.0 + INSIDE_TOL)
                        }
                        Domain::Rectangle { width, .. } => {
                            x.abs() <= 0.5 * width * (1.0 + INSIDE_TOL)
                        }
                        Domain::Periodic { .. } => true,
                    };
                    assert_eq!(lat.exists[p], inside, "{domain:?} ({i}, {j})");
                }
            }
            assert!(lat.nodes.windows(2).all(|w| w[0] < w[1]));
            let listed: Vec<(usize, f64, f64)> = lat.nodes_with_positions().collect();
            assert_eq!(listed.len(), lat.nodes.len());
            for (&p, &(q, x, y)) in lat.nodes.iter().zip(&listed) {
                let (px, py) = lat.position(p);
                assert_eq!(
                    (p, x.to_bits(), y.to_bits()),
                    (q, px.to_bits(), py.to_bits())
                );
            }
            for &p in &lat.nodes {
                for b in 0..6 {
                    let want = lat.periodic || lat.exists[lat.neighbour(p, b)];
                    assert_eq!(
                        lat.mask[p] >> b & 1 == 1,
                        want,
                        "{domain:?} node {p} bond {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn half_disc_counts_and_neighbour_distances() {
        let lat = Lattice::new(0.5, Domain::HalfDisc { radius: 5.0 });
        // Area πR²/2 over the cell area √3 d²/2 gives the expected count to within the
        // perimeter's share.
        let expected = std::f64::consts::PI * 25.0 / 2.0 / (SQRT3_2 * 0.25);
        let n = lat.node_count() as f64;
        assert!((n - expected).abs() < 0.15 * expected, "{n} vs {expected}");
        // Every bond joins nodes exactly d apart along its direction.
        for &p in &lat.nodes {
            let (x, y) = lat.position(p);
            for b in 0..6 {
                if lat.mask[p] & (1 << b) != 0 {
                    let q = lat.neighbour(p, b);
                    let (qx, qy) = lat.position(q);
                    let (nx, ny) = DIRECTIONS[b];
                    assert!((qx - x - 0.5 * nx).abs() < 1e-12 && (qy - y - 0.5 * ny).abs() < 1e-12);
                    // Bonds are symmetric.
                    assert!(lat.mask[q] & (1 << ((b + 3) % 6)) != 0);
                }
            }
        }
        // The source node sits at the origin on the surface row.
        let src = lat.nearest_node(0.0, 0.0).unwrap();
        assert_eq!(lat.position(src), (0.0, 0.0));
        assert!(lat.nearest_node(0.0, 1.0).is_none());
    }

    #[test]
    fn periodic_box_has_full_masks() {
        let lat = Lattice::new(1.0, Domain::Periodic { nx: 6, ny: 4 });
        assert_eq!(lat.node_count(), 24);
        assert!(lat.nodes.iter().all(|&p| lat.mask[p] == FULL_MASK));
        assert_eq!(lat.bond_count(), 72);
    }
}
