//! The skeleton the exports draw: of all learned edges (every pair of keypoints, each with
//! a weight), the maximum spanning tree, which joins every keypoint through the strongest
//! edges with no cycle (J - 1 edges for J keypoints). Kruskal's algorithm on at most
//! J (J - 1) / 2 edges, by hand: a few lines, no graph crate needed.

/// The rule [`spanning_tree`] follows, as the exports state it.
pub const TREE_RULE: &str = "the maximum spanning tree of the learned edge weights (the \
    strongest edges that join every keypoint without a cycle: Kruskal's algorithm, ties to \
    the edge listed first); every learned edge and its weight is listed below and in \
    skeleton.toml.";

/// The edges of the maximum spanning tree (forest, where the edges do not join every
/// keypoint) of `edges` weighted by `weights`, in order of decreasing weight (ties: the edge
/// listed first). Edges with a non-finite weight are left out; an edge naming a keypoint
/// past `keypoints` is too.
///
/// ```
/// let edges = [[0, 1], [1, 2], [0, 2], [2, 3]];
/// let weights = [0.9, 0.2, 0.5, 0.1];
/// assert_eq!(
///     predictions::tree::spanning_tree(4, &edges, &weights),
///     [[0, 1], [0, 2], [2, 3]]
/// );
/// ```
pub fn spanning_tree(keypoints: usize, edges: &[[usize; 2]], weights: &[f64]) -> Vec<[usize; 2]> {
    let mut order: Vec<usize> = (0..edges.len().min(weights.len()))
        .filter(|&e| weights[e].is_finite() && edges[e].iter().all(|&k| k < keypoints))
        .collect();
    order.sort_by(|&a, &b| weights[b].total_cmp(&weights[a]).then(a.cmp(&b)));
    let mut parent: Vec<usize> = (0..keypoints).collect();
    fn root(parent: &mut [usize], mut k: usize) -> usize {
        while parent[k] != k {
            parent[k] = parent[parent[k]];
            k = parent[k];
        }
        k
    }
    let mut tree = Vec::with_capacity(keypoints.saturating_sub(1));
    for e in order {
        let [a, b] = edges[e];
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        if ra != rb {
            parent[ra] = rb;
            tree.push(edges[e]);
        }
    }
    tree
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair of `j` keypoints, as the network learns them.
    fn all_pairs(j: usize) -> Vec<[usize; 2]> {
        (0..j)
            .flat_map(|a| (a + 1..j).map(move |b| [a, b]))
            .collect()
    }

    #[test]
    fn a_complete_graph_becomes_a_tree_of_its_strongest_edges() {
        // 10 keypoints, 45 edges: a chain 0-1-...-9 weighted 1, everything else 0.1.
        let edges = all_pairs(10);
        let weights: Vec<f64> = edges
            .iter()
            .map(|&[a, b]| if b == a + 1 { 1.0 } else { 0.1 })
            .collect();
        let tree = spanning_tree(10, &edges, &weights);
        assert_eq!(tree, (0..9).map(|a| [a, a + 1]).collect::<Vec<_>>());
        // Its total weight is the largest of any spanning tree: no swap of a tree edge for
        // an outside edge that reconnects the two halves gains weight.
        let total: f64 = tree
            .iter()
            .map(|e| weights[edges.iter().position(|x| x == e).unwrap()])
            .sum();
        assert_eq!(total, 9.0);
    }

    #[test]
    fn ties_go_to_the_first_edge_and_bad_edges_are_left_out() {
        let edges = [[0, 1], [1, 2], [0, 2], [2, 5], [2, 3]];
        let weights = [0.5, 0.5, 0.5, 9.0, f64::NAN];
        assert_eq!(spanning_tree(4, &edges, &weights), [[0, 1], [1, 2]]);
        assert!(spanning_tree(0, &[], &[]).is_empty());
    }
}
