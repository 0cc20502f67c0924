//! The damped normal equations `(H + lambda I) delta = -g`: block structure,
//! and the dense and sparse Cholesky backends.
//!
//! `H = sum J^T Omega J` is accumulated per block of two free vertices into
//! contiguous dense block storage (`blocks`), then scattered into the backend's
//! matrix: a dense column-major matrix for small problems, or faer's CSC upper
//! triangle for large ones. The sparse backend orders the *block* graph with AMD
//! (one pivot per vertex, as g2o does), expands it to scalars, and computes faer's
//! symbolic Cholesky once; each LM iteration only refactorizes numerically.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side, Spec};

/// faer's scratch memory, reused across factorizations.
struct Scratch(MemBuffer);

impl std::fmt::Debug for Scratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Scratch")
    }
}

/// Which linear solver the optimizer uses for the normal equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// Dense Cholesky up to [`DENSE_MAX_DIM`] scalar unknowns, sparse above.
    #[default]
    Auto,
    /// Dense storage, factored over the structural pattern of `L` with the block
    /// AMD ordering: best for a few dozen unknowns (`O(n^2)` memory).
    Dense,
    /// Sparse supernodal Cholesky (faer) with a block AMD ordering.
    Sparse,
}

/// Up to this many scalar unknowns [`LinearSolver::Auto`] picks the dense path.
pub const DENSE_MAX_DIM: usize = 96;

/// The solver that was used, for reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearSolverKind {
    /// Dense Cholesky.
    Dense,
    /// Sparse Cholesky.
    Sparse,
}

/// An upper block of `H`: rows of free vertex `row`, columns of free vertex `col`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Block {
    pub(crate) row: u32,
    pub(crate) col: u32,
    /// Start of its column-major values in the block storage.
    pub(crate) start: usize,
}

/// The block pattern of `H`, upper triangle, and its storage layout.
#[derive(Debug)]
pub(crate) struct BlockPattern {
    /// Tangent offset of each free vertex, plus the total.
    pub(crate) offsets: Vec<usize>,
    pub(crate) blocks: Vec<Block>,
    /// For each free vertex, the index of its diagonal block.
    pub(crate) diagonal: Vec<u32>,
    /// Total number of stored block values.
    pub(crate) len: usize,
}

impl BlockPattern {
    pub(crate) fn dim(&self) -> usize {
        *self.offsets.last().unwrap_or(&0)
    }
    pub(crate) fn block_dims(&self, b: &Block) -> (usize, usize) {
        let (r, c) = (b.row as usize, b.col as usize);
        (self.offsets[r + 1] - self.offsets[r], self.offsets[c + 1] - self.offsets[c])
    }
    /// For each block column, its `(block row, block index)` pairs, rows ascending.
    pub(crate) fn block_columns(&self) -> Vec<Vec<(u32, usize)>> {
        let nb = self.offsets.len() - 1;
        let mut columns: Vec<Vec<(u32, usize)>> = vec![Vec::new(); nb];
        for (k, b) in self.blocks.iter().enumerate() {
            columns[b.col as usize].push((b.row, k));
        }
        for c in &mut columns {
            c.sort_unstable();
        }
        columns
    }

    /// Positions in block storage of the diagonal entries of `H`, in scalar order.
    pub(crate) fn diagonal_positions(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.dim());
        for (v, &b) in self.diagonal.iter().enumerate() {
            let d = self.offsets[v + 1] - self.offsets[v];
            let start = self.blocks[b as usize].start;
            out.extend((0..d).map(|i| start + i + i * d));
        }
        out
    }
}

/// A Cholesky backend for `(H + lambda I) x = rhs`.
#[derive(Debug)]
pub(crate) enum Backend {
    Dense(Dense),
    Sparse(Box<Sparse>),
}

impl Backend {
    pub(crate) fn new(pattern: &BlockPattern, kind: LinearSolverKind) -> Result<Self, String> {
        Ok(match kind {
            LinearSolverKind::Dense => Backend::Dense(Dense::new(pattern)?),
            LinearSolverKind::Sparse => Backend::Sparse(Box::new(Sparse::new(pattern)?)),
        })
    }

    pub(crate) fn kind(&self) -> LinearSolverKind {
        match self {
            Backend::Dense(_) => LinearSolverKind::Dense,
            Backend::Sparse(_) => LinearSolverKind::Sparse,
        }
    }

    /// Copies `H` from block storage into the backend matrix.
    pub(crate) fn load(&mut self, values: &[f64]) {
        match self {
            Backend::Dense(d) => d.load(values),
            Backend::Sparse(s) => s.load(values),
        }
    }

    /// Factorizes `H + lambda I` and overwrites `rhs` with the solution.
    /// Returns `false` if the matrix was not numerically positive definite.
    pub(crate) fn solve(&mut self, diag: &[f64], lambda: f64, rhs: &mut [f64]) -> bool {
        match self {
            Backend::Dense(d) => d.solve(diag, lambda, rhs),
            Backend::Sparse(s) => s.solve(diag, lambda, rhs),
        }
    }
}

/// Dense column-major storage of the permuted `P H P^T`, factored over the
/// structural pattern of its Cholesky factor only.
///
/// For the few dozen unknowns this path serves (one frame of pose lifting has
/// 45), general Cholesky codes spend more on set-up than on arithmetic, and a
/// dense factorization does `n^3 / 6` multiply-adds where the block-sparse
/// pattern needs a few hundred. So the block AMD ordering is applied, the
/// pattern of `L` (with fill) is computed once, and the numeric factorization and
/// the solves visit only that pattern (docs/benchmarks.md has the measurements).
#[derive(Debug)]
pub(crate) struct Dense {
    n: usize,
    /// Lower triangle of `P H P^T`, column-major; zero outside the pattern.
    h: Vec<f64>,
    factor: Vec<f64>,
    /// For each block storage value, its index in `h` (`usize::MAX` for the
    /// strictly upper part of diagonal blocks).
    scatter: Vec<usize>,
    /// Index in `h` of each original unknown's diagonal entry.
    diagonal: Vec<usize>,
    /// `perm[old] = new`.
    perm: Vec<usize>,
    /// Strictly lower pattern of `L`, by column: `rows[col_ptr[k]..col_ptr[k + 1]]`, ascending.
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    work: Vec<f64>,
}

impl Dense {
    fn new(pattern: &BlockPattern) -> Result<Self, String> {
        let n = pattern.dim();
        let nb = pattern.offsets.len() - 1;
        let columns = pattern.block_columns();
        let order = block_amd(&columns, nb)?;
        let mut perm = vec![0usize; n];
        let mut next = 0;
        for &v in &order {
            for p in &mut perm[pattern.offsets[v]..pattern.offsets[v + 1]] {
                *p = next;
                next += 1;
            }
        }
        // Where each block value lands in the permuted lower triangle.
        let mut structure = vec![false; n * n];
        let mut scatter = vec![usize::MAX; pattern.len];
        for b in &pattern.blocks {
            let (dr, dc) = pattern.block_dims(b);
            let r0 = pattern.offsets[b.row as usize];
            let c0 = pattern.offsets[b.col as usize];
            for j in 0..dc {
                for i in 0..dr {
                    if b.row == b.col && i < j {
                        continue;
                    }
                    let (pi, pj) = (perm[r0 + i], perm[c0 + j]);
                    let (row, col) = (pi.max(pj), pi.min(pj));
                    scatter[b.start + i + j * dr] = row + col * n;
                    structure[row + col * n] = true;
                }
            }
        }
        // Symbolic factorization: the fill of column k is every pair of its rows.
        let mut col_ptr = vec![0usize];
        let mut rows = Vec::new();
        for k in 0..n {
            let start = rows.len();
            rows.extend((k + 1..n).filter(|&i| structure[i + k * n]));
            let col = &rows[start..];
            for (a, &i) in col.iter().enumerate() {
                for &j in &col[..=a] {
                    structure[i + j * n] = true;
                }
            }
            col_ptr.push(rows.len());
        }
        let diagonal = (0..n).map(|old| perm[old] * (n + 1)).collect();
        Ok(Self {
            n,
            h: vec![0.0; n * n],
            factor: vec![0.0; n * n],
            scatter,
            diagonal,
            perm,
            col_ptr,
            rows,
            work: vec![0.0; n],
        })
    }

    fn load(&mut self, values: &[f64]) {
        for (&dst, &v) in self.scatter.iter().zip(values) {
            if dst != usize::MAX {
                self.h[dst] = v;
            }
        }
    }

    fn solve(&mut self, diag: &[f64], lambda: f64, rhs: &mut [f64]) -> bool {
        let n = self.n;
        let (f, h) = (&mut self.factor, &self.h);
        for k in 0..n {
            f[k * (n + 1)] = h[k * (n + 1)];
            for &i in &self.rows[self.col_ptr[k]..self.col_ptr[k + 1]] {
                f[i + k * n] = h[i + k * n];
            }
        }
        for (&pos, &d) in self.diagonal.iter().zip(diag) {
            f[pos] = d + lambda;
        }
        // Right-looking: scale column k, then update the later columns it touches.
        for k in 0..n {
            let pivot = f[k * (n + 1)];
            if !pivot.is_finite() || pivot <= 0.0 {
                return false;
            }
            let d = pivot.sqrt();
            f[k * (n + 1)] = d;
            let inv = 1.0 / d;
            let col = &self.rows[self.col_ptr[k]..self.col_ptr[k + 1]];
            for &i in col {
                f[i + k * n] *= inv;
            }
            for (a, &i) in col.iter().enumerate() {
                let lik = f[i + k * n];
                for &j in &col[..=a] {
                    f[i + j * n] -= lik * f[j + k * n];
                }
            }
        }
        // Solve in the permuted space: x = P^T L^-T L^-1 P b.
        let w = &mut self.work;
        for (old, &new) in self.perm.iter().enumerate() {
            w[new] = rhs[old];
        }
        for k in 0..n {
            w[k] /= f[k * (n + 1)];
            let wk = w[k];
            for &i in &self.rows[self.col_ptr[k]..self.col_ptr[k + 1]] {
                w[i] -= f[i + k * n] * wk;
            }
        }
        for k in (0..n).rev() {
            let mut acc = w[k];
            for &i in &self.rows[self.col_ptr[k]..self.col_ptr[k + 1]] {
                acc -= f[i + k * n] * w[i];
            }
            w[k] = acc / f[k * (n + 1)];
        }
        for (old, &new) in self.perm.iter().enumerate() {
            rhs[old] = w[new];
        }
        rhs.iter().all(|x| x.is_finite())
    }

    /// Entries of the Cholesky factor (fill), for diagnostics.
    #[cfg(test)]
    pub(crate) fn factor_len(&self) -> usize {
        self.n + self.rows.len()
    }
}

/// Sparse upper-triangular CSC `H` with a cached symbolic Cholesky.
#[derive(Debug)]
pub(crate) struct Sparse {
    pattern: SymbolicSparseColMat<usize>,
    values: Vec<f64>,
    /// For each block storage value, its position in `values` (`usize::MAX` for
    /// the strictly lower part of diagonal blocks).
    scatter: Vec<usize>,
    /// Positions of the diagonal in `values`.
    diagonal: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    mem: Scratch,
}

impl Sparse {
    fn new(pattern: &BlockPattern) -> Result<Self, String> {
        let n = pattern.dim();
        let nb = pattern.offsets.len() - 1;
        let columns = pattern.block_columns();

        // Fill-reducing ordering of the block graph, expanded to scalars.
        let perm = block_amd(&columns, nb)?;
        let mut fwd = Vec::with_capacity(n);
        for &v in &perm {
            fwd.extend(pattern.offsets[v]..pattern.offsets[v + 1]);
        }
        let mut inv = vec![0usize; n];
        for (new, &old) in fwd.iter().enumerate() {
            inv[old] = new;
        }

        // Scalar CSC of the upper triangle, and where each block value lands.
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        let mut scatter = vec![usize::MAX; pattern.len];
        let mut diagonal = vec![0usize; n];
        col_ptr.push(0usize);
        for (bc, rows) in columns.iter().enumerate() {
            let c0 = pattern.offsets[bc];
            let dc = pattern.offsets[bc + 1] - c0;
            for j in 0..dc {
                for &(br, k) in rows {
                    let b = &pattern.blocks[k];
                    let r0 = pattern.offsets[br as usize];
                    let dr = pattern.offsets[br as usize + 1] - r0;
                    let len = if br as usize == bc { j + 1 } else { dr };
                    for i in 0..len {
                        scatter[b.start + i + j * dr] = row_idx.len();
                        row_idx.push(r0 + i);
                    }
                    if br as usize == bc {
                        diagonal[c0 + j] = row_idx.len() - 1;
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        let nnz = row_idx.len();
        let pattern_csc = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let perm_ref = faer::perm::PermRef::new_checked(&fwd, &inv, n);
        let symbolic = factorize_symbolic_cholesky(
            pattern_csc.as_ref(),
            Side::Upper,
            SymmetricOrdering::Custom(perm_ref),
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| format!("symbolic cholesky failed: {e:?}"))?;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Spec::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let l_values = vec![0.0; symbolic.len_val()];
        Ok(Self {
            pattern: pattern_csc,
            values: vec![0.0; nnz],
            scatter,
            diagonal,
            symbolic,
            l_values,
            mem: Scratch(MemBuffer::new(req)),
        })
    }

    fn load(&mut self, values: &[f64]) {
        for (&dst, &v) in self.scatter.iter().zip(values) {
            if dst != usize::MAX {
                self.values[dst] = v;
            }
        }
    }

    fn solve(&mut self, diag: &[f64], lambda: f64, rhs: &mut [f64]) -> bool {
        for (&pos, &d) in self.diagonal.iter().zip(diag) {
            self.values[pos] = d + lambda;
        }
        let n = rhs.len();
        let a = SparseColMatRef::new(self.pattern.as_ref(), &self.values);
        let stack = MemStack::new(&mut self.mem.0);
        let llt = match self.symbolic.factorize_numeric_llt::<f64>(
            &mut self.l_values,
            a,
            Side::Upper,
            LltRegularization::default(),
            Par::Seq,
            stack,
            Spec::default(),
        ) {
            Ok(llt) => llt,
            Err(_) => return false,
        };
        let x = MatMut::from_column_major_slice_mut(rhs, n, 1);
        let stack = MemStack::new(&mut self.mem.0);
        llt.solve_in_place_with_conj(Conj::No, x, Par::Seq, stack);
        rhs.iter().all(|x| x.is_finite())
    }

    /// Entries of the Cholesky factor (fill), for diagnostics.
    #[cfg(test)]
    pub(crate) fn factor_len(&self) -> usize {
        self.l_values.len()
    }
}

/// Approximate minimum degree ordering of the block graph (`fwd[new] = old`).
fn block_amd(columns: &[Vec<(u32, usize)>], nb: usize) -> Result<Vec<usize>, String> {
    if nb == 0 {
        return Ok(Vec::new());
    }
    let mut col_ptr = Vec::with_capacity(nb + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0usize);
    for rows in columns {
        row_idx.extend(rows.iter().map(|&(r, _)| r as usize));
        col_ptr.push(row_idx.len());
    }
    let nnz = row_idx.len();
    let a = faer::sparse::SymbolicSparseColMatRef::new_checked(nb, nb, &col_ptr, None, &row_idx);
    let mut fwd = vec![0usize; nb];
    let mut inv = vec![0usize; nb];
    let mut mem = MemBuffer::new(faer::sparse::linalg::amd::order_scratch::<usize>(nb, nnz));
    faer::sparse::linalg::amd::order(
        &mut fwd,
        &mut inv,
        a,
        faer::sparse::linalg::amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| format!("amd ordering failed: {e:?}"))?;
    Ok(fwd)
}
