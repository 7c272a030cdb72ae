//! Thinning: dropping what a figure cannot show, so files stay small (a sweep has ~10⁵ points,
//! a p–q walk 5·10⁴ vertices) without changing the picture. Both work on canvas coordinates.

use std::collections::HashSet;

/// Scatter thinning: of the markers whose centres fall in the same `cell`×`cell` square of the
/// canvas, only the first is kept (an identical marker drawn on top adds nothing). Returns the
/// indices kept, in order.
pub fn thin_scatter(canvas: &[(f64, f64)], cell: f64) -> Vec<usize> {
    let cell = if cell > 0.0 { cell } else { 1.0 };
    let mut seen = HashSet::with_capacity(canvas.len());
    canvas
        .iter()
        .enumerate()
        .filter(|(_, (x, y))| {
            let key = ((x / cell).floor() as i64, (y / cell).floor() as i64);
            seen.insert(key)
        })
        .map(|(i, _)| i)
        .collect()
}

/// Polyline thinning: a vertex closer than `tolerance` (in both coordinates) to the last kept
/// vertex is dropped; the first and the last vertex are always kept. The drawn line moves by at
/// most `tolerance`. Returns the indices kept, in order.
pub fn thin_path(canvas: &[(f64, f64)], tolerance: f64) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::with_capacity(canvas.len().min(1 << 16));
    for (i, p) in canvas.iter().enumerate() {
        match kept.last() {
            Some(&k) => {
                let q = canvas[k];
                if (p.0 - q.0).abs() >= tolerance || (p.1 - q.1).abs() >= tolerance {
                    kept.push(i);
                }
            }
            None => kept.push(i),
        }
    }
    if let (Some(&k), n) = (kept.last(), canvas.len())
        && n > 0
        && k != n - 1
    {
        kept.push(n - 1);
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scatter_keeps_one_marker_per_cell_and_every_separate_one() {
        // A 10 × 10 lattice two units apart: nothing shares a cell.
        let lattice: Vec<(f64, f64)> = (0..100)
            .map(|i| (f64::from(i % 10) * 2.0, f64::from(i / 10) * 2.0))
            .collect();
        assert_eq!(thin_scatter(&lattice, 1.0).len(), 100);
        // Each point four times, jittered inside its cell: a quarter is kept, the first of each.
        let repeated: Vec<(f64, f64)> = lattice
            .iter()
            .flat_map(|&(x, y)| (0..4).map(move |k| (x + 0.2 * f64::from(k), y + 0.1)))
            .collect();
        let kept = thin_scatter(&repeated, 1.0);
        assert_eq!(kept.len(), 100);
        assert!(kept.iter().all(|i| i % 4 == 0));
    }

    #[test]
    fn path_keeps_the_ends_and_moves_the_line_by_less_than_the_tolerance() {
        // 1000 vertices along a line 0.01 apart, then a jump: a tolerance of 0.495 keeps every
        // 50th vertex.
        let mut line: Vec<(f64, f64)> = (0..1000).map(|i| (f64::from(i) * 0.01, 0.0)).collect();
        line.push((20.0, 5.0));
        let kept = thin_path(&line, 0.495);
        assert_eq!(kept.first(), Some(&0));
        assert_eq!(kept.last(), Some(&1000));
        assert_eq!(kept.len(), 20 + 1, "0, 50, …, 950 and the jump");
        assert!(kept[..20].iter().enumerate().all(|(k, &i)| i == 50 * k));
        for w in kept.windows(2) {
            let q = line[w[0]];
            for p in &line[w[0]..w[1]] {
                assert!(
                    (p.0 - q.0).abs() < 0.495,
                    "a dropped vertex is near the kept one"
                );
            }
        }
        // The last vertex is kept even when it is close to the one before.
        assert_eq!(thin_path(&line[..1000], 0.495).last(), Some(&999));
        assert!(thin_path(&[], 1.0).is_empty());
        assert_eq!(thin_path(&[(1.0, 1.0)], 1.0), vec![0]);
    }
}
