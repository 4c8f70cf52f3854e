//! A small dense row-major matrix for the model building (sizes up to a few tens).

use core::ops::{Index, IndexMut};

/// A dense `rows × cols` matrix, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Mat {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Mat {
    /// Zeros.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            data: vec![0.0; rows * cols],
        }
    }

    /// The identity.
    pub fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n, n);
        for i in 0..n {
            m[(i, i)] = 1.0;
        }
        m
    }

    /// From row-major data (`data.len() == rows · cols`).
    pub fn from_vec(rows: usize, cols: usize, data: Vec<f64>) -> Self {
        assert_eq!(data.len(), rows * cols, "matrix data length");
        Self { rows, cols, data }
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The row-major data.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The row-major data, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Column `j`, copied.
    pub fn col(&self, j: usize) -> Vec<f64> {
        (0..self.rows).map(|i| self[(i, j)]).collect()
    }

    /// `self · b`.
    pub fn mul(&self, b: &Mat) -> Mat {
        assert_eq!(self.cols, b.rows, "matrix product shapes");
        let mut c = Mat::zeros(self.rows, b.cols);
        for i in 0..self.rows {
            for k in 0..self.cols {
                let a = self[(i, k)];
                if a == 0.0 {
                    continue;
                }
                for j in 0..b.cols {
                    c.data[i * b.cols + j] += a * b.data[k * b.cols + j];
                }
            }
        }
        c
    }

    /// `self · v`.
    pub fn mul_vec(&self, v: &[f64]) -> Vec<f64> {
        assert_eq!(self.cols, v.len(), "matrix-vector shapes");
        (0..self.rows)
            .map(|i| self.row(i).iter().zip(v).map(|(a, b)| a * b).sum())
            .collect()
    }

    /// `selfᵀ`.
    pub fn t(&self) -> Mat {
        let mut c = Mat::zeros(self.cols, self.rows);
        for i in 0..self.rows {
            for j in 0..self.cols {
                c[(j, i)] = self[(i, j)];
            }
        }
        c
    }

    /// `self + b`.
    pub fn add(&self, b: &Mat) -> Mat {
        assert_eq!(
            (self.rows, self.cols),
            (b.rows, b.cols),
            "matrix sum shapes"
        );
        Mat {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().zip(&b.data).map(|(x, y)| x + y).collect(),
        }
    }

    /// `self − b`.
    pub fn sub(&self, b: &Mat) -> Mat {
        self.add(&b.scale(-1.0))
    }

    /// `s · self`.
    pub fn scale(&self, s: f64) -> Mat {
        Mat {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().map(|x| x * s).collect(),
        }
    }

    /// `(self + selfᵀ)/2`.
    pub fn symmetrized(&self) -> Mat {
        self.add(&self.t()).scale(0.5)
    }

    /// Copies `b` into the block starting at `(r, c)`.
    pub fn set_block(&mut self, r: usize, c: usize, b: &Mat) {
        for i in 0..b.rows {
            for j in 0..b.cols {
                self[(r + i, c + j)] = b[(i, j)];
            }
        }
    }

    /// The block of `rows × cols` starting at `(r, c)`.
    pub fn block(&self, r: usize, c: usize, rows: usize, cols: usize) -> Mat {
        let mut b = Mat::zeros(rows, cols);
        for i in 0..rows {
            for j in 0..cols {
                b[(i, j)] = self[(r + i, c + j)];
            }
        }
        b
    }

    /// `vᵀ self v` for a square matrix.
    pub fn quad(&self, v: &[f64]) -> f64 {
        v.iter()
            .zip(self.mul_vec(v))
            .map(|(a, b)| a * b)
            .sum::<f64>()
    }

    /// `self⁻¹ b` by Gauss–Jordan with partial pivoting (the core's); `None` when singular.
    pub fn solve(&self, b: &Mat) -> Option<Mat> {
        assert_eq!(self.rows, self.cols, "solve needs a square matrix");
        assert_eq!(self.rows, b.rows, "solve shapes");
        let n = self.rows;
        let w = n + b.cols;
        let mut a = vec![0.0; n * w];
        for i in 0..n {
            a[i * w..i * w + n].copy_from_slice(self.row(i));
            a[i * w + n..(i + 1) * w].copy_from_slice(b.row(i));
        }
        if !gyroaid_core::model_kalman::dense::gauss_jordan(&mut a, n, w) {
            return None;
        }
        let mut x = Mat::zeros(n, b.cols);
        for i in 0..n {
            x.data[i * b.cols..(i + 1) * b.cols].copy_from_slice(&a[i * w + n..(i + 1) * w]);
        }
        Some(x)
    }

    /// `self⁻¹ b` for a symmetric positive definite `self` (Cholesky); `None` otherwise.
    pub fn cholesky_solve(&self, b: &[f64]) -> Option<Vec<f64>> {
        let n = self.rows;
        assert_eq!(n, self.cols, "Cholesky needs a square matrix");
        assert_eq!(n, b.len(), "Cholesky shapes");
        let mut l = self.data.clone();
        for j in 0..n {
            let mut d = l[j * n + j];
            for k in 0..j {
                d -= l[j * n + k] * l[j * n + k];
            }
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let s = d.sqrt();
            l[j * n + j] = s;
            for i in j + 1..n {
                let mut v = l[i * n + j];
                let (ri, rj) = (&l[i * n..i * n + j], &l[j * n..j * n + j]);
                v -= ri.iter().zip(rj).map(|(a, b)| a * b).sum::<f64>();
                l[i * n + j] = v / s;
            }
        }
        let mut y = b.to_vec();
        for i in 0..n {
            let v = y[i] - (0..i).map(|k| l[i * n + k] * y[k]).sum::<f64>();
            y[i] = v / l[i * n + i];
        }
        for i in (0..n).rev() {
            let v = y[i] - (i + 1..n).map(|k| l[k * n + i] * y[k]).sum::<f64>();
            y[i] = v / l[i * n + i];
        }
        Some(y)
    }

    /// The largest absolute entry.
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

impl Index<(usize, usize)> for Mat {
    type Output = f64;
    #[inline]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        &self.data[i * self.cols + j]
    }
}

impl IndexMut<(usize, usize)> for Mat {
    #[inline]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        &mut self.data[i * self.cols + j]
    }
}
