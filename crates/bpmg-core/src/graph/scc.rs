//! Strongly connected components by an iterative Tarjan (an explicit stack instead of
//! recursion, so a 100,000-frame chain cannot overflow the thread stack).

/// A directed graph in compressed sparse rows: node `v`'s successors are
/// `targets[start[v]..start[v + 1]]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Csr {
    /// Row starts, one per node plus one.
    pub start: Vec<u32>,
    /// Edge targets.
    pub targets: Vec<u32>,
}

impl Csr {
    /// Builds the rows from an edge list over `nodes` nodes.
    ///
    /// # Panics
    /// If an edge names a node `>= nodes`.
    #[cfg(test)]
    #[must_use]
    pub fn from_edges(nodes: usize, edges: &[(u32, u32)]) -> Self {
        Self::from_edge_fn(nodes, || edges.iter().copied())
    }

    /// Builds the rows from a function that lists the edges (called twice: once to count, once
    /// to fill), so that no edge list has to be held in memory.
    ///
    /// # Panics
    /// If an edge names a node `>= nodes`, or the two calls list different edges.
    #[must_use]
    pub fn from_edge_fn<I: Iterator<Item = (u32, u32)>>(nodes: usize, edges: impl Fn() -> I) -> Self {
        let mut start = vec![0u32; nodes + 1];
        for (from, to) in edges() {
            assert!((from as usize) < nodes && (to as usize) < nodes, "edge outside the graph");
            start[from as usize + 1] += 1;
        }
        for v in 0..nodes {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut targets = vec![0u32; start[nodes] as usize];
        for (from, to) in edges() {
            targets[fill[from as usize] as usize] = to;
            fill[from as usize] += 1;
        }
        Self { start, targets }
    }

    /// Number of nodes.
    #[inline]
    #[must_use]
    pub fn nodes(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    #[inline]
    fn successors(&self, v: usize) -> &[u32] {
        &self.targets[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// The strongly connected component of every node, numbered in the order Tarjan's algorithm
/// closes them (reverse topological order of the condensation).
#[must_use]
pub fn components(graph: &Csr) -> Vec<u32> {
    const UNSEEN: u32 = u32::MAX;
    let n = graph.nodes();
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut component = vec![UNSEEN; n];
    // The explicit call stack: (node, position in its successor list).
    let mut calls: Vec<(u32, u32)> = Vec::new();
    let (mut counter, mut next_component) = (0u32, 0u32);
    for root in 0..n {
        if index[root] != UNSEEN {
            continue;
        }
        index[root] = counter;
        low[root] = counter;
        counter += 1;
        stack.push(root as u32);
        on_stack[root] = true;
        calls.push((root as u32, 0));
        while let Some(&mut (v, ref mut pos)) = calls.last_mut() {
            let v = v as usize;
            let succ = graph.successors(v);
            if (*pos as usize) < succ.len() {
                let w = succ[*pos as usize] as usize;
                *pos += 1;
                if index[w] == UNSEEN {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w as u32);
                    on_stack[w] = true;
                    calls.push((w as u32, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            calls.pop();
            if let Some(&(parent, _)) = calls.last() {
                let parent = parent as usize;
                low[parent] = low[parent].min(low[v]);
            }
            if low[v] == index[v] {
                while let Some(w) = stack.pop() {
                    on_stack[w as usize] = false;
                    component[w as usize] = next_component;
                    if w as usize == v {
                        break;
                    }
                }
                next_component += 1;
            }
        }
    }
    component
}

/// Marks the nodes of the largest strongly connected component. Ties go to the component
/// holding the smallest node index, so the result depends only on the graph. An empty graph
/// gives an empty vector.
#[cfg(test)]
#[must_use]
pub fn largest_component(graph: &Csr) -> Vec<bool> {
    largest_component_counting(graph, |_| true)
}

/// Marks the nodes of the strongly connected component with the most nodes for which `counts`
/// holds (the frames of the behaviours a part plays in); ties go to the one with more nodes in
/// all, then to the one holding the smallest node index. With `counts` always true it is
/// [`largest_component`].
#[must_use]
pub fn largest_component_counting(graph: &Csr, counts: impl Fn(usize) -> bool) -> Vec<bool> {
    let component = components(graph);
    let count = component.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut size = vec![0usize; count];
    let mut counted = vec![0usize; count];
    let mut first = vec![usize::MAX; count];
    for (v, &c) in component.iter().enumerate() {
        size[c as usize] += 1;
        counted[c as usize] += usize::from(counts(v));
        first[c as usize] = first[c as usize].min(v);
    }
    let best = (0..count).max_by(|&x, &y| {
        counted[x].cmp(&counted[y]).then(size[x].cmp(&size[y])).then(first[y].cmp(&first[x]))
    });
    match best {
        Some(b) => component.iter().map(|&c| c as usize == b).collect(),
        None => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_components_of_a_hand_made_graph() {
        // 0 → 1 → 2 → 0 (a cycle of 3), 2 → 3, 3 → 4 → 5 → 6 → 3 (a cycle of 4), 7 alone,
        // 8 ⇄ 9.
        let edges = [(0, 1), (1, 2), (2, 0), (2, 3), (3, 4), (4, 5), (5, 6), (6, 3), (8, 9), (9, 8)];
        let g = Csr::from_edges(10, &edges);
        let c = components(&g);
        assert_eq!(c[0], c[1]);
        assert_eq!(c[1], c[2]);
        assert_eq!(c[3], c[4]);
        assert_eq!(c[5], c[6]);
        assert_eq!(c[3], c[6]);
        assert_ne!(c[0], c[3]);
        assert_ne!(c[7], c[0]);
        assert_ne!(c[7], c[3]);
        assert_eq!(c[8], c[9]);
        let keep = largest_component(&g);
        assert_eq!(keep, vec![false, false, false, true, true, true, true, false, false, false]);
    }

    #[test]
    fn ties_go_to_the_smallest_node_and_edge_cases_hold() {
        let g = Csr::from_edges(5, &[(3, 4), (4, 3), (1, 2), (2, 1)]);
        assert_eq!(largest_component(&g), vec![false, true, true, false, false]);
        assert!(largest_component(&Csr::from_edges(0, &[])).is_empty());
        // No edges: every node is its own component; node 0 wins the tie.
        assert_eq!(largest_component(&Csr::from_edges(3, &[])), vec![true, false, false]);
    }

    #[test]
    fn the_counted_nodes_choose_the_component() {
        // Two cycles: {0, 1, 2} (three nodes) and {3, 4} (two).
        let g = Csr::from_edges(5, &[(0, 1), (1, 2), (2, 0), (3, 4), (4, 3)]);
        assert_eq!(largest_component(&g), vec![true, true, true, false, false]);
        assert_eq!(largest_component_counting(&g, |_| true), largest_component(&g));
        // Counting only nodes 2..5, the smaller cycle holds more of them (2 against 1).
        assert_eq!(largest_component_counting(&g, |v| v >= 2), vec![false, false, false, true, true]);
        // No node counts: the largest in all, as without counting.
        assert_eq!(largest_component_counting(&g, |_| false), largest_component(&g));
        // A tie in counted nodes goes to the larger component.
        assert_eq!(largest_component_counting(&g, |v| v == 0 || v == 3), largest_component(&g));
    }

    #[test]
    fn long_chain_does_not_overflow() {
        let n = 200_000u32;
        let mut edges: Vec<(u32, u32)> = (0..n - 1).map(|v| (v, v + 1)).collect();
        edges.push((n - 1, 0));
        edges.push((n / 2, n / 4));
        let keep = largest_component(&Csr::from_edges(n as usize, &edges));
        assert!(keep.iter().all(|&k| k));
    }
}
