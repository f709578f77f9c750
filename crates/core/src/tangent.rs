//! The tangent stiffness of a system's intact bonds over its free dofs, assembled straight into
//! compressed sparse columns: the lower triangle only, the half a Cholesky reads.
//!
//! Why not triplets: a Newton step used to list every bond's 6×6 block as (row, column, value)
//! triplets and let the sparse library sort and sum them. On the 800-spacing strip those
//! triplets alone were 0.6 GB, and sorting them (and the page faults of allocating them again
//! every step) cost more than the factorisation. Here the pattern is built once from the bond
//! graph (each free dof's column holds the dofs of its particle and of its neighbours), and every
//! assembly adds each bond's Hessian into its known places, bond by bond in slot order, so the
//! sums have a fixed order and the matrix costs 12 bytes a stored entry. The Lanczos products of
//! the stability estimate and the Ritz values of the relaxation time use the same matrix through
//! [`Tangent::mul`].

use crate::bond::bond_hessian;
use crate::system::System;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

/// The lower triangle of the tangent stiffness over the free dofs, in compressed columns.
#[derive(Clone, Debug)]
pub struct Tangent {
    n: usize,
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    /// The stored values, column by column, N/m, N or N·m as the dofs pair.
    pub values: Vec<f64>,
}

/// The six dofs (3·p + c) of a bond between particles `i` and `j`.
fn bond_dofs(i: usize, j: usize) -> [usize; 6] {
    [3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2]
}

impl Tangent {
    /// The pattern of `s`'s intact bonds over the free dofs `map` (3·p + c → free index, or
    /// `u32::MAX` for a held dof; `n` free dofs), values zero.
    pub fn pattern(s: &System, map: &[u32], n: usize) -> Tangent {
        let np = s.particles();
        // Neighbours of every particle, sorted, with the particle itself.
        let mut degree = vec![1u32; np + 1];
        for k in s.intact() {
            let (i, j) = s.ends(k);
            degree[i] += 1;
            degree[j] += 1;
        }
        let mut start = vec![0usize; np + 1];
        for p in 0..np {
            start[p + 1] = start[p] + degree[p] as usize;
        }
        let mut fill = start.clone();
        let mut nbr = vec![0u32; start[np]];
        for p in 0..np {
            nbr[fill[p]] = p as u32;
            fill[p] += 1;
        }
        for k in s.intact() {
            let (i, j) = s.ends(k);
            nbr[fill[i]] = j as u32;
            fill[i] += 1;
            nbr[fill[j]] = i as u32;
            fill[j] += 1;
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0u32);
        let mut row_idx = Vec::new();
        for p in 0..np {
            let list = &mut nbr[start[p]..fill[p]];
            list.sort_unstable();
            for c in 0..3 {
                let f = map[3 * p + c];
                if f == u32::MAX {
                    continue;
                }
                let mut last = u32::MAX;
                for &q in list.iter() {
                    if q == last {
                        continue;
                    }
                    last = q;
                    for c2 in 0..3 {
                        let f2 = map[3 * q as usize + c2];
                        if f2 != u32::MAX && f2 >= f {
                            row_idx.push(f2);
                        }
                    }
                }
                col_ptr.push(row_idx.len() as u32);
            }
        }
        debug_assert_eq!(col_ptr.len(), n + 1);
        let values = vec![0.0; row_idx.len()];
        Tangent { n, col_ptr, row_idx, values }
    }

    /// Free dofs.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Stored entries (the lower triangle with the diagonal).
    pub fn stored(&self) -> usize {
        self.row_idx.len()
    }

    /// Where (row `r`, column `c`), r ≥ c, is stored.
    fn position(&self, r: u32, c: u32) -> usize {
        let (a, b) = (self.col_ptr[c as usize] as usize, self.col_ptr[c as usize + 1] as usize);
        match self.row_idx[a..b].binary_search(&r) {
            Ok(k) => a + k,
            Err(_) => unreachable!("the pattern holds every intact bond's dofs"),
        }
    }

    /// Adds `d[f]` to the diagonal entry of every free dof f (a mass matrix's, say).
    pub fn add_diagonal(&mut self, d: &[f64]) {
        for (f, &v) in d.iter().enumerate().take(self.n) {
            let at = self.position(f as u32, f as u32);
            self.values[at] += v;
        }
    }

    /// The tangent of `s` at its current state (the intact bonds the pattern was built for).
    pub fn assemble(&mut self, s: &System, map: &[u32]) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
        for k in s.intact() {
            let (i, j) = s.ends(k);
            let h = bond_hessian(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
            let dofs = bond_dofs(i, j);
            for (a, &da) in dofs.iter().enumerate() {
                let fa = map[da];
                if fa == u32::MAX {
                    continue;
                }
                for (b, &db) in dofs.iter().enumerate() {
                    let fb = map[db];
                    if fb != u32::MAX && fa >= fb {
                        let at = self.position(fa, fb);
                        self.values[at] += h[a][b];
                    }
                }
            }
        }
    }

    /// The pattern as faer's symbolic matrix (lower triangle).
    pub fn symbolic(&self) -> SymbolicSparseColMatRef<'_, u32> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }

    /// The matrix as faer's (lower triangle).
    pub fn as_faer(&self) -> SparseColMatRef<'_, u32, f64> {
        SparseColMatRef::new(self.symbolic(), &self.values)
    }

    /// Both triangles as (row, column, value) triplets, for the LU fallback.
    pub fn full_triplets(&self) -> Vec<faer::sparse::Triplet<u32, u32, f64>> {
        let mut t = Vec::with_capacity(2 * self.stored());
        for c in 0..self.n {
            for k in self.col_ptr[c] as usize..self.col_ptr[c + 1] as usize {
                let r = self.row_idx[k];
                t.push(faer::sparse::Triplet::new(r, c as u32, self.values[k]));
                if r as usize != c {
                    t.push(faer::sparse::Triplet::new(c as u32, r, self.values[k]));
                }
            }
        }
        t
    }

    /// y = K·x over the free dofs (both triangles from the stored one).
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..self.n {
            let xc = x[c];
            let mut acc = 0.0;
            for k in self.col_ptr[c] as usize..self.col_ptr[c + 1] as usize {
                let (r, v) = (self.row_idx[k] as usize, self.values[k]);
                y[r] += v * xc;
                if r != c {
                    acc += v * x[r];
                }
            }
            y[c] += acc;
        }
    }
}

/// Leaves of the nested dissection below this many dofs keep their own order.
const DISSECTION_LEAF: usize = 64;

impl Tangent {
    /// A nested-dissection order of the free dofs (position → dof): the graph of the stored
    /// entries is split by a breadth-first level set from a pseudo-peripheral dof (on a lattice,
    /// a line across it), both halves are ordered the same way, and the separator comes after
    /// them. On a 2D grid this keeps the Cholesky factor near n·log n entries, where a minimum
    /// degree order grows faster; it is used for the largest grids only
    /// ([`crate::statics::NESTED_DISSECTION_MIN_DOFS`]).
    pub fn nested_dissection(&self) -> Vec<u32> {
        let n = self.n;
        let (start, adj) = self.graph();
        let mut order = Vec::with_capacity(n);
        let mut mark = vec![u32::MAX; n];
        let mut level = vec![u32::MAX; n];
        let mut next_mark = 0u32;
        enum Task {
            Split(Vec<u32>),
            Emit(Vec<u32>),
        }
        let mut tasks = vec![Task::Split((0..n as u32).collect())];
        while let Some(t) = tasks.pop() {
            let nodes = match t {
                Task::Emit(v) => {
                    order.extend_from_slice(&v);
                    continue;
                }
                Task::Split(v) => v,
            };
            if nodes.len() <= DISSECTION_LEAF {
                order.extend_from_slice(&nodes);
                continue;
            }
            let id = next_mark;
            next_mark += 1;
            for &v in &nodes {
                mark[v as usize] = id;
            }
            let bfs = |from: u32, level: &mut Vec<u32>| -> Vec<u32> {
                let mut seen = vec![from];
                level[from as usize] = 0;
                let mut k = 0;
                while k < seen.len() {
                    let v = seen[k] as usize;
                    for &w in &adj[start[v]..start[v + 1]] {
                        if mark[w as usize] == id && level[w as usize] == u32::MAX {
                            level[w as usize] = level[v] + 1;
                            seen.push(w);
                        }
                    }
                    k += 1;
                }
                seen
            };
            // Farthest from an arbitrary dof, then levels from there.
            let first = bfs(nodes[0], &mut level);
            let far = *first.last().expect("the start is seen");
            first.iter().for_each(|&v| level[v as usize] = u32::MAX);
            let seen = bfs(far, &mut level);
            if seen.len() < nodes.len() {
                // Disconnected: the part reached and the rest, each on its own.
                let rest: Vec<u32> = nodes.iter().copied().filter(|&v| level[v as usize] == u32::MAX).collect();
                seen.iter().for_each(|&v| level[v as usize] = u32::MAX);
                tasks.push(Task::Split(rest));
                tasks.push(Task::Split(seen));
                continue;
            }
            let depth = level[*seen.last().unwrap() as usize] as usize + 1;
            let mut count = vec![0usize; depth];
            for &v in &seen {
                count[level[v as usize] as usize] += 1;
            }
            let (mut m, mut acc) = (0, 0);
            while m + 1 < depth && acc + count[m] < nodes.len() / 2 {
                acc += count[m];
                m += 1;
            }
            let (mut a, mut b, mut s) = (Vec::new(), Vec::new(), Vec::new());
            for &v in &nodes {
                let l = level[v as usize] as usize;
                if l < m {
                    a.push(v)
                } else if l > m {
                    b.push(v)
                } else {
                    s.push(v)
                }
                level[v as usize] = u32::MAX;
            }
            if a.is_empty() || b.is_empty() {
                order.extend_from_slice(&nodes);
                continue;
            }
            tasks.push(Task::Emit(s));
            tasks.push(Task::Split(b));
            tasks.push(Task::Split(a));
        }
        order
    }

    /// The symmetric graph of the stored entries: each dof's neighbours.
    fn graph(&self) -> (Vec<usize>, Vec<u32>) {
        let n = self.n;
        let mut degree = vec![0usize; n + 1];
        for c in 0..n {
            for k in self.col_ptr[c] as usize..self.col_ptr[c + 1] as usize {
                let r = self.row_idx[k] as usize;
                if r != c {
                    degree[r] += 1;
                    degree[c] += 1;
                }
            }
        }
        let mut start = vec![0usize; n + 1];
        for v in 0..n {
            start[v + 1] = start[v] + degree[v];
        }
        let mut fill = start.clone();
        let mut adj = vec![0u32; start[n]];
        for c in 0..n {
            for k in self.col_ptr[c] as usize..self.col_ptr[c + 1] as usize {
                let r = self.row_idx[k] as usize;
                if r != c {
                    adj[fill[r]] = c as u32;
                    fill[r] += 1;
                    adj[fill[c]] = r as u32;
                    fill[c] += 1;
                }
            }
        }
        (start, adj)
    }
}
