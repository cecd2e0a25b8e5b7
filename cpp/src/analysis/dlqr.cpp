#include "stridemap/analysis/dlqr.hpp"

#include "stridemap/core/errors.hpp"

namespace stridemap {

DlqrResult dlqr(const Mat& A, const Mat& B, const Mat& Q, const Mat& R) {
  const auto n = A.rows(), m = B.cols();
  if (A.cols() != n || n == 0) throw InvalidArgument("A", "must be square and non-empty");
  if (B.rows() != n || m == 0) throw InvalidArgument("B", "must have as many rows as A");
  if (Q.rows() != n || Q.cols() != n) throw InvalidArgument("Q", "must be n x n");
  if (R.rows() != m || R.cols() != m) throw InvalidArgument("R", "must be m x m");
  if (!A.allFinite() || !B.allFinite()) throw InvalidArgument("A", "A and B must be finite");
  if (!Q.allFinite() || (Q - Q.transpose()).norm() > 1e-10 * (1.0 + Q.norm()))
    throw InvalidArgument("Q", "must be finite and symmetric");
  if (!R.allFinite() || (R - R.transpose()).norm() > 1e-10 * (1.0 + R.norm()))
    throw InvalidArgument("R", "must be finite and symmetric");
  Eigen::SelfAdjointEigenSolver<Mat> eq(Q), er(R);
  if (eq.eigenvalues().minCoeff() < -1e-12 * (1.0 + Q.norm()))
    throw InvalidArgument("Q", "must be positive semi-definite");
  if (!(er.eigenvalues().minCoeff() > 0.0)) throw InvalidArgument("R", "must be positive definite");

  Mat Ak = A, Gk = B * R.llt().solve(B.transpose()), Hk = Q;
  const Mat I = Mat::Identity(n, n);
  bool converged = false;
  for (int it = 0; it < 100; ++it) {
    const Mat W = I + Gk * Hk;
    Eigen::PartialPivLU<Mat> lu(W);
    const Mat WA = lu.solve(Ak), WG = lu.solve(Gk);
    const Mat Hn = Hk + Ak.transpose() * Hk * WA;
    Gk = Gk + Ak * WG * Ak.transpose();
    Ak = Ak * WA;
    const double change = (Hn - Hk).norm();
    Hk = 0.5 * (Hn + Hn.transpose());
    if (!Hk.allFinite()) break;
    if (change <= 1e-13 * (1.0 + Hk.norm())) {
      converged = true;
      break;
    }
  }
  if (!converged) throw ConvergenceError("dlqr: the Riccati iteration did not converge ((A, B) not stabilisable?)");
  DlqrResult r;
  r.P = Hk;
  r.K = (R + B.transpose() * Hk * B).ldlt().solve(B.transpose() * Hk * A);
  if (!r.K.allFinite() || !r.P.allFinite())
    throw ConvergenceError("dlqr: overflow in the Riccati solution (rescale A, B, Q, R)");
  Eigen::EigenSolver<Mat> es(A - B * r.K, false);
  r.closed_loop_eigenvalues = es.eigenvalues();
  if (r.closed_loop_eigenvalues.cwiseAbs().maxCoeff() >= 1.0)
    throw ConvergenceError("dlqr: the Riccati solution does not stabilise (A, B) (not stabilisable?)");
  return r;
}

}  // namespace stridemap
