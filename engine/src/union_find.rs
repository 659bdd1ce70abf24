//! Connected components by union–find (path halving), shared by the ejecta clusters, the
//! projectile's fragments and the target's connectivity check. Each component's root is its
//! lowest index, so labels do not depend on the order in which links are added.

/// Disjoint sets over `0..n`.
pub struct UnionFind(Vec<usize>);

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }

    /// The lowest index of `a`'s component.
    pub fn root(&mut self, mut a: usize) -> usize {
        while self.0[a] != a {
            self.0[a] = self.0[self.0[a]];
            a = self.0[a];
        }
        a
    }

    /// Merges the components of `a` and `b`.
    pub fn join(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.root(a), self.root(b));
        self.0[ra.max(rb)] = ra.min(rb);
    }

    /// The root of every item.
    pub fn roots(&mut self) -> Vec<usize> {
        (0..self.0.len()).map(|a| self.root(a)).collect()
    }

    /// (number of components, size of the largest).
    pub fn count_and_largest(&mut self) -> (usize, usize) {
        let mut size = vec![0usize; self.0.len()];
        for r in self.roots() {
            size[r] += 1;
        }
        (size.iter().filter(|&&s| s > 0).count(), size.iter().copied().max().unwrap_or(0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Roots are the lowest index whatever the order of the joins; counts and sizes.
    #[test]
    fn components_and_their_lowest_roots() {
        let mut u = UnionFind::new(6);
        for (a, b) in [(4, 2), (5, 4), (3, 1)] {
            u.join(a, b);
        }
        assert_eq!(u.roots(), [0, 1, 2, 1, 2, 2]);
        assert_eq!(u.count_and_largest(), (3, 3));
    }
}
