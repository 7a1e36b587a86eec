//! The small dense decompositions the core needs (with `batch`, the only users of faer):
//! the SVD of a 3×3 (the nearest rotation for `from_matrix` with `orthonormalize`, and Wahba's
//! problem in `align_vectors`) and the self-adjoint eigendecomposition of a 4×4 (Markley's
//! quaternion mean).
//!
//! Both run with `Par::Seq`: a 3×3 or a 4×4 gains nothing from threads, and faer's global
//! parallelism (set by the service at start-up) is left alone.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::{Mat, Par};

use crate::error::{Error, ErrorCode, Result};
use crate::rotation::{Mat3, Vec3};
#[cfg(test)]
use crate::scale::scale_for;

/// The SVD m = U diag(s) Vᵀ of a finite 3×3: U and V orthogonal (their determinants may be −1),
/// singular values descending. Row-major in and out, like [`Mat3`].
pub(crate) fn svd3(m: &Mat3) -> Result<(Mat3, Vec3, Mat3)> {
    if !m.iter().flatten().all(|v| v.is_finite()) {
        return Err(Error::new(ErrorCode::NonFiniteInput, "the matrix must be finite"));
    }
    let a = Mat::<f64>::from_fn(3, 3, |i, j| m[i][j]);
    let mut u = Mat::<f64>::zeros(3, 3);
    let mut v = Mat::<f64>::zeros(3, 3);
    let mut s = faer::diag::Diag::<f64>::zeros(3);
    let par = Par::Seq;
    let scratch = svd::svd_scratch::<f64>(
        3,
        3,
        ComputeSvdVectors::Full,
        ComputeSvdVectors::Full,
        par,
        Default::default(),
    );
    svd::svd(
        a.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(scratch)),
        Default::default(),
    )
    .map_err(|_| Error::new(ErrorCode::NotARotation, "the SVD did not converge"))?;
    let sv = s.column_vector();
    let out_u: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| u[(i, j)]));
    let out_v: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| v[(i, j)]));
    let out_s: Vec3 = [sv[0], sv[1], sv[2]];
    let all_finite = out_u.iter().chain(out_v.iter()).flatten().chain(out_s.iter());
    if !all_finite.clone().all(|x| x.is_finite()) {
        return Err(Error::new(ErrorCode::NotARotation, "the SVD did not converge"));
    }
    Ok((out_u, out_s, out_v))
}

/// The eigendecomposition of a finite symmetric 4×4 (only the lower triangle is read):
/// eigenvalues ascending, orthonormal eigenvectors as the columns (`vecs[row][col]`).
pub(crate) fn sym_eig4(m: &[[f64; 4]; 4]) -> Result<([f64; 4], [[f64; 4]; 4])> {
    if !m.iter().flatten().all(|v| v.is_finite()) {
        return Err(Error::new(ErrorCode::NonFiniteInput, "the matrix must be finite"));
    }
    let a = Mat::<f64>::from_fn(4, 4, |i, j| m[i][j]);
    let mut u = Mat::<f64>::zeros(4, 4);
    let mut s = faer::diag::Diag::<f64>::zeros(4);
    let par = Par::Seq;
    let scratch =
        evd::self_adjoint_evd_scratch::<f64>(4, ComputeEigenvectors::Yes, par, Default::default());
    evd::self_adjoint_evd(
        a.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(scratch)),
        Default::default(),
    )
    .map_err(|_| {
        Error::new(ErrorCode::InvalidQuaternion, "the eigendecomposition did not converge")
    })?;
    let sv = s.column_vector();
    let vals = [sv[0], sv[1], sv[2], sv[3]];
    let vecs: [[f64; 4]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| u[(i, j)]));
    if !vals.iter().chain(vecs.iter().flatten()).all(|x| x.is_finite()) {
        return Err(Error::new(
            ErrorCode::InvalidQuaternion,
            "the eigendecomposition did not converge",
        ));
    }
    Ok((vals, vecs))
}

#[must_use]
pub(crate) fn det3(m: &Mat3) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// a · bᵀ (a times the transpose of b), row-major.
#[must_use]
pub(crate) fn mul_abt(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2])
    })
}

#[cfg(test)]
#[must_use]
pub(crate) fn mul_vec(m: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svd_reconstructs() {
        let m = [[1.0, 2.0, 3.0], [-4.0, 5.0, 0.5], [0.25, -1.0, 2.0]];
        let (u, s, v) = svd3(&m).unwrap();
        assert!(s[0] >= s[1] && s[1] >= s[2] && s[2] >= 0.0);
        let us: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| u[i][j] * s[j]));
        let back = mul_abt(&us, &v);
        for i in 0..3 {
            for j in 0..3 {
                assert!((back[i][j] - m[i][j]).abs() < 1e-14, "{back:?}");
            }
        }
    }

    #[test]
    fn eig_of_diagonal() {
        let m = [
            [3.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 4.0, 0.0],
            [0.0, 0.0, 0.0, 2.0],
        ];
        let (vals, vecs) = sym_eig4(&m).unwrap();
        assert_eq!(vals, [1.0, 2.0, 3.0, 4.0]);
        assert!((vecs[2][3].abs() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn scale_handles_subnormals() {
        let m = 3.0 * f64::MIN_POSITIVE * f64::EPSILON;
        let s = scale_for(m);
        assert!(m * s > 1e-30 && m * s < 1.0);
        assert_eq!(scale_for(0.0), 1.0);
        assert!((1.0..2.0).contains(&(1e308 * scale_for(1e308))));
    }
}
