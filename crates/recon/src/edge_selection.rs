//! Which overlapping pairs to register: each view's best-overlapping neighbours, and what keeps the
//! views connected.

use crate::PairParams;

/// The pairs worth registering among `overlaps` (`(i, j, ratio)` of `n` views): those among the
/// `params.max_neighbours` largest ratios of `i` or of `j`, plus a maximum spanning forest of the
/// ratios, so that the kept pairs join the same views as all of them. In the original order.
///
/// Every pair costs a registration, and on a ring of views most pairs far apart overlap a little,
/// add little that the near ones do not say, and are the ones that fail.
pub fn select_edges(
    n: usize,
    overlaps: &[(usize, usize, f64)],
    params: &PairParams,
) -> Vec<(usize, usize, f64)> {
    let Some(k) = params.max_neighbours else {
        return overlaps.to_vec();
    };
    let mut order: Vec<usize> = (0..overlaps.len()).collect();
    order.sort_by(|&a, &b| overlaps[b].2.total_cmp(&overlaps[a].2).then(a.cmp(&b)));
    let mut keep = vec![false; overlaps.len()];
    let mut taken = vec![0usize; n];
    // Kruskal on descending overlap: the forest's edges.
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for &e in &order {
        let (i, j, _) = overlaps[e];
        if i >= n || j >= n {
            continue;
        }
        if taken[i] < k || taken[j] < k {
            keep[e] = true;
        }
        taken[i] += 1;
        taken[j] += 1;
        let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
        if ri != rj {
            parent[ri] = rj;
            keep[e] = true;
        }
    }
    overlaps
        .iter()
        .zip(keep)
        .filter_map(|(o, k)| k.then_some(*o))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joined(n: usize, edges: &[(usize, usize, f64)]) -> bool {
        let mut seen = vec![false; n];
        seen[0] = true;
        for _ in 0..n {
            for &(i, j, _) in edges {
                if seen[i] || seen[j] {
                    seen[i] = true;
                    seen[j] = true;
                }
            }
        }
        seen.iter().all(|&s| s)
    }

    #[test]
    fn keeps_the_best_neighbours_and_the_connections() {
        // A ring of 8 views: neighbours overlap 0.6, next-but-one 0.3, the rest 0.12; view 7
        // overlaps only view 6, weakly.
        let n = 8;
        let mut overlaps = Vec::new();
        for i in 0..7 {
            for j in i + 1..7 {
                let d = (j - i).min(7 + i - j);
                overlaps.push((i, j, [0.0, 0.6, 0.3, 0.12][d.min(3)]));
            }
        }
        overlaps.push((6, 7, 0.11));
        let params = PairParams {
            max_neighbours: Some(2),
            ..PairParams::default()
        };
        let kept = select_edges(n, &overlaps, &params);
        assert!(kept.len() < overlaps.len());
        assert!(joined(n, &kept), "{kept:?}");
        assert!(
            kept.contains(&(6, 7, 0.11)),
            "the only link of view 7 stays"
        );
        assert!(kept.iter().all(|e| e.2 >= 0.11));
        // Each of the ring's views keeps its two best (its ring neighbours).
        for i in 0..7 {
            let near = kept
                .iter()
                .filter(|e| (e.0 == i || e.1 == i) && e.2 == 0.6)
                .count();
            assert_eq!(near, 2, "view {i}");
        }
        assert!(
            kept.windows(2)
                .all(|w| overlaps.iter().position(|o| *o == w[0])
                    < overlaps.iter().position(|o| *o == w[1]))
        );
        let all = PairParams {
            max_neighbours: None,
            ..PairParams::default()
        };
        assert_eq!(select_edges(n, &overlaps, &all), overlaps);
    }
}
