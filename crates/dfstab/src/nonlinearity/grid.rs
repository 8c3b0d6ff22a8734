//! A describing function's branches at every node of a grid, stored flat: one array of points
//! and one of offsets, so that a table of `n` nodes costs two allocations, not one per node
//! (what [`crate::balance::DfTable`] holds and [`super::Nonlinearity::tabulate`] returns).

use crate::labels::DfPoint;

/// The branches at every node of a grid, in node order: node `k`'s are
/// `points[offsets[k]..offsets[k + 1]]` ([`DfGrid::node`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DfGrid {
    points: Vec<DfPoint>,
    offsets: Vec<usize>,
}

impl DfGrid {
    /// An empty grid with room for `nodes` nodes of one branch each.
    pub fn with_capacity(nodes: usize) -> Self {
        let mut offsets = Vec::with_capacity(nodes + 1);
        offsets.push(0);
        DfGrid {
            points: Vec::with_capacity(nodes),
            offsets,
        }
    }

    /// Appends a node with the branches `bs` (possibly none).
    pub fn push(&mut self, bs: impl IntoIterator<Item = DfPoint>) {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        self.points.extend(bs);
        self.offsets.push(self.points.len());
    }

    /// Appends every node of `other`, in order.
    pub fn append(&mut self, other: &DfGrid) {
        for k in 0..other.len() {
            self.push(other.node(k).iter().copied());
        }
    }

    /// The nodes of `parts` one after the other (the rows of a table).
    pub fn concat(parts: &[DfGrid]) -> Self {
        let nodes = parts.iter().map(DfGrid::len).sum();
        let mut grid = DfGrid::with_capacity(nodes);
        for p in parts {
            grid.append(p);
        }
        grid
    }

    /// The number of nodes.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether the grid has no node.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The branches at node `k`.
    ///
    /// # Panics
    ///
    /// When `k >= self.len()` (as slice indexing does).
    pub fn node(&self, k: usize) -> &[DfPoint] {
        &self.points[self.offsets[k]..self.offsets[k + 1]]
    }

    /// Every point of every node, in node order (node `k`'s from [`DfGrid::offset`]`(k)`).
    pub fn points(&self) -> &[DfPoint] {
        &self.points
    }

    /// Where node `k`'s branches start in [`DfGrid::points`].
    pub fn offset(&self, k: usize) -> usize {
        self.offsets[k]
    }
}

impl FromIterator<Vec<DfPoint>> for DfGrid {
    fn from_iter<I: IntoIterator<Item = Vec<DfPoint>>>(iter: I) -> Self {
        let mut g = DfGrid::with_capacity(0);
        for bs in iter {
            g.push(bs);
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::labels::{BranchKind, BranchLabel};
    use num_complex::Complex64;

    fn p(x: f64) -> DfPoint {
        DfPoint {
            n: Complex64::new(x, 0.0),
            branch: BranchLabel::of(BranchKind::Chain),
            attracting: true,
        }
    }

    #[test]
    fn nodes_keep_their_branches_in_order() {
        let mut g = DfGrid::with_capacity(3);
        g.push([p(1.0)]);
        g.push([]);
        g.push([p(2.0), p(3.0)]);
        assert_eq!(g.len(), 3);
        assert_eq!(g.node(0), &[p(1.0)]);
        assert!(g.node(1).is_empty());
        assert_eq!(g.node(2), &[p(2.0), p(3.0)]);
        assert_eq!(g.offset(2), 1);
        let mut h = DfGrid::default();
        h.append(&g);
        h.append(&g);
        assert_eq!(h.len(), 6);
        assert_eq!(h.node(5), &[p(2.0), p(3.0)]);
        let f: DfGrid = vec![vec![p(1.0)], vec![], vec![p(2.0), p(3.0)]]
            .into_iter()
            .collect();
        assert_eq!(f, g);
        assert_eq!(DfGrid::concat(&[g.clone(), g]), h);
    }
}
