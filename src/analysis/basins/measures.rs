//! Measures of a basin map: the basin entropy of Daza et al. (2016) and Lenci & Rega's
//! integrity factor.
//!
//! **Basin entropy.** The map is cut into boxes of b × b cells (b = [`ENTROPY_BOX`]; cells past
//! the last whole box are left out). In box i, p_ij is the share of its cells in basin j and
//! S_i = Σ_j p_ij ln(1/p_ij) (natural logarithm). S_b = (1/N) Σ_i S_i over all N boxes;
//! S_bb = (1/N_b) Σ_i S_i over the N_b boxes on a boundary (more than one basin). S_bb > ln 2
//! is a sufficient condition for a fractal boundary.
//!
//! **Integrity factor.** For an attractor with a point in the slice's window, the radius of the
//! largest disc around the point's projection that holds only cells of its basin (the window's
//! edge bounds the disc too), in units of the window (each axis scaled to [0, 1]) and divided by
//! ½, so a basin filling the window around a central attractor has factor 1. An attractor with
//! several section points takes the largest disc over them; one whose projection lies in another
//! basin has factor 0.

use serde::Serialize;

/// The edge of an entropy box, in cells (Daza et al.'s choice).
pub const ENTROPY_BOX: usize = 5;

/// S_b and S_bb of a map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Entropy {
    #[serde(rename = "S_b")]
    pub s_b: f64,
    #[serde(rename = "S_bb")]
    pub s_bb: f64,
    /// The box edge in cells.
    #[serde(rename = "box")]
    pub box_cells: usize,
    /// The whole boxes the map holds, and those on a boundary: S_bb > ln 2 says "fractal" only
    /// over many boundary boxes and where two basins meet (three meeting at a smooth triple
    /// point give up to ln 3) — [`Entropy::fractal`].
    pub boxes: usize,
    pub boundary_boxes: usize,
}

/// The fewest boundary boxes over which S_bb > ln 2 is taken to mean a fractal boundary.
pub const FRACTAL_MIN_BOXES: usize = 16;

impl Entropy {
    /// S_bb > ln 2 over at least [`FRACTAL_MIN_BOXES`] boundary boxes.
    pub fn fractal(&self) -> bool {
        self.s_bb > std::f64::consts::LN_2 && self.boundary_boxes >= FRACTAL_MIN_BOXES
    }
}

/// The basin entropy of the labels `labels` (row-major, `nx` per row, `ny` rows).
pub fn basin_entropy(labels: &[u32], nx: usize, ny: usize) -> Entropy {
    let b = ENTROPY_BOX;
    let (mut total, mut boundary, mut boxes, mut boundary_boxes) = (0.0, 0.0, 0usize, 0usize);
    let mut counts: Vec<(u32, usize)> = Vec::new();
    for bj in 0..ny / b {
        for bi in 0..nx / b {
            counts.clear();
            for j in bj * b..(bj + 1) * b {
                for i in bi * b..(bi + 1) * b {
                    let l = labels[j * nx + i];
                    match counts.iter_mut().find(|(c, _)| *c == l) {
                        Some(e) => e.1 += 1,
                        None => counts.push((l, 1)),
                    }
                }
            }
            let n = (b * b) as f64;
            let s: f64 = counts
                .iter()
                .map(|&(_, c)| {
                    let p = c as f64 / n;
                    -p * p.ln()
                })
                .sum();
            total += s;
            boxes += 1;
            if counts.len() > 1 {
                boundary += s;
                boundary_boxes += 1;
            }
        }
    }
    Entropy {
        s_b: if boxes > 0 { total / boxes as f64 } else { 0.0 },
        s_bb: if boundary_boxes > 0 {
            boundary / boundary_boxes as f64
        } else {
            0.0
        },
        box_cells: b,
        boxes,
        boundary_boxes,
    }
}

/// The integrity factor of basin `label` around the points `centres` (in the slice's plane,
/// as fractions (u, v) ∈ [0, 1]² of the window): the rules of the module documentation.
pub fn integrity_factor(
    labels: &[u32],
    nx: usize,
    ny: usize,
    label: u32,
    centres: &[(f64, f64)],
) -> f64 {
    let cell = |u: f64, v: f64| {
        let i = (u * (nx - 1) as f64).round();
        let j = (v * (ny - 1) as f64).round();
        (i >= 0.0 && j >= 0.0 && i < nx as f64 && j < ny as f64).then_some((i as usize, j as usize))
    };
    let du = 1.0 / (nx - 1) as f64;
    let dv = 1.0 / (ny - 1) as f64;
    let mut best = 0.0f64;
    for &(u, v) in centres {
        let Some((ci, cj)) = cell(u, v) else { continue };
        if labels[cj * nx + ci] != label {
            continue;
        }
        // The window's edge, then every cell of another basin, bounds the disc.
        let mut r = u.min(1.0 - u).min(v).min(1.0 - v).max(0.0);
        for j in 0..ny {
            for i in 0..nx {
                if labels[j * nx + i] != label {
                    // The disc must not reach the foreign cell's half-cell neighbourhood.
                    let dx = ((i as f64 * du - u).abs() - 0.5 * du).max(0.0);
                    let dy = ((j as f64 * dv - v).abs() - 0.5 * dv).max(0.0);
                    r = r.min(dx.hypot(dy));
                }
            }
        }
        best = best.max(r);
    }
    (best / 0.5).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng, rngs::StdRng};

    #[test]
    fn one_colour_has_no_entropy() {
        let e = basin_entropy(&vec![3; 50 * 50], 50, 50);
        assert_eq!((e.s_b, e.s_bb, e.box_cells, e.boxes), (0.0, 0.0, 5, 100));
        assert!(!e.fractal());
        let tiny = basin_entropy(&[0, 1, 2, 0], 2, 2);
        assert_eq!(
            (tiny.boxes, tiny.s_bb),
            (0, 0.0),
            "no whole box: nothing measured"
        );
    }

    /// Two colours at random: each box holds c ~ Binomial(25, ½) of one colour, so
    /// E[S_i] = Σ_c C(25,c)/2²⁵ · h(c/25), h the binary entropy, a direct sum (0.6780…),
    /// just below ln 2.
    #[test]
    fn random_colours_approach_ln_2() {
        let mut rng = StdRng::seed_from_u64(7);
        let (nx, ny) = (500, 500);
        let labels: Vec<u32> = (0..nx * ny).map(|_| rng.random_range(0..2)).collect();
        let e = basin_entropy(&labels, nx, ny);
        let mut expected = 0.0;
        let mut binom = 1.0f64;
        for c in 0..=25u32 {
            if c > 0 {
                binom *= (26 - c) as f64 / c as f64;
            }
            let p = c as f64 / 25.0;
            let h = if c == 0 || c == 25 {
                0.0
            } else {
                -p * p.ln() - (1.0 - p) * (1.0 - p).ln()
            };
            expected += binom / 2f64.powi(25) * h;
        }
        assert!((e.s_b - expected).abs() < 0.005, "{} vs {expected}", e.s_b);
        assert!(expected < std::f64::consts::LN_2 && expected > 0.67);
        assert!(e.s_bb >= e.s_b);
        assert!(!e.fractal(), "below ln 2");
    }

    #[test]
    fn a_smooth_boundary_stays_below_ln_2() {
        let (nx, ny) = (200, 200);
        let labels: Vec<u32> = (0..nx * ny)
            .map(|c| {
                let (i, j) = ((c % nx) as f64, (c / nx) as f64);
                u32::from((i - 100.0).hypot(j - 100.0) < 61.3)
            })
            .collect();
        let e = basin_entropy(&labels, nx, ny);
        assert!(e.s_bb > 0.0 && e.s_bb < std::f64::consts::LN_2, "{e:?}");
        assert!(e.s_b < 0.1 * e.s_bb, "few boxes on a curve: {e:?}");
    }

    #[test]
    fn the_integrity_factor_is_the_largest_safe_disc() {
        // A disc of radius 0.25 (window units) of basin 1 around the centre, basin 0 outside.
        let n = 201;
        let labels: Vec<u32> = (0..n * n)
            .map(|c| {
                let (u, v) = ((c % n) as f64 / 200.0, (c / n) as f64 / 200.0);
                u32::from((u - 0.5).hypot(v - 0.5) <= 0.25)
            })
            .collect();
        let f = integrity_factor(&labels, n, n, 1, &[(0.5, 0.5)]);
        assert!((f - 0.5).abs() < 0.02, "{f}");
        // Off centre: the disc shrinks by the offset; outside its basin: 0.
        let g = integrity_factor(&labels, n, n, 1, &[(0.6, 0.5)]);
        assert!((g - 0.3).abs() < 0.02, "{g}");
        assert_eq!(integrity_factor(&labels, n, n, 1, &[(0.05, 0.05)]), 0.0);
        // The whole window: bounded by its edge.
        let all = vec![1u32; n * n];
        assert!((integrity_factor(&all, n, n, 1, &[(0.5, 0.5)]) - 1.0).abs() < 1e-12);
    }
}
