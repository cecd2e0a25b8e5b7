#include "stridemap/dynamics/constrained_dynamics.hpp"

#include <cmath>
#include <string>

#include "stridemap/core/errors.hpp"

namespace stridemap {

namespace {

std::string shape(Eigen::Index r, Eigen::Index c) {
  return std::to_string(r) + " x " + std::to_string(c);
}

void require_finite(const char* name, const Mat& M) {
  if (!M.allFinite()) throw InvalidArgument(name, "must be finite");
}
void require_finite(const char* name, const Vec& v) {
  if (!v.allFinite()) throw InvalidArgument(name, "must be finite");
}
void require_size(const char* name, const Vec& v, Eigen::Index n, const char* what) {
  if (v.size() != n)
    throw InvalidArgument(name, "expected length " + std::to_string(n) + " (" + what + "), got " +
                                    std::to_string(v.size()));
  require_finite(name, v);
}

/// Singular values of M in decreasing order.
Vec singular_values(const Mat& M) { return Eigen::JacobiSVD<Mat>(M).singularValues(); }

/// Numerical rank of M with the relative tolerance kRankTolerance.
Eigen::Index numerical_rank(const Mat& M) {
  if (M.size() == 0) return 0;
  const Vec s = singular_values(M);
  if (!(s[0] > 0.0)) return 0;
  Eigen::Index r = 0;
  while (r < s.size() && s[r] > kRankTolerance * s[0]) ++r;
  return r;
}

/// Validated mass matrix and constraint Jacobian, with the factors every
/// function needs: A = L L^T, A^-1 E^T and S = E A^-1 E^T = Ls Ls^T.
struct Factored {
  Eigen::Index n = 0, m = 0;
  Eigen::LLT<Mat> A_llt;
  Mat Ainv_Et;             ///< A^-1 E^T, n x m
  Eigen::LLT<Mat> S_llt;   ///< of E A^-1 E^T, m x m
};

Factored factor(const Mat& A, const Mat& E) {
  Factored F;
  F.n = A.rows();
  if (F.n == 0 || A.cols() != F.n)
    throw InvalidArgument("A", "must be square and non-empty, got " + shape(A.rows(), A.cols()));
  require_finite("A", A);
  if ((A - A.transpose()).norm() > 1e-10 * (1.0 + A.norm()))
    throw InvalidArgument("A", "the mass matrix must be symmetric");
  const Eigen::SelfAdjointEigenSolver<Mat> eig(A, Eigen::EigenvaluesOnly);
  const double lmax = eig.eigenvalues().maxCoeff(), lmin = eig.eigenvalues().minCoeff();
  if (!(lmin > kRankTolerance * lmax))
    throw InvalidArgument("A", "the mass matrix must be positive definite (eigenvalues from " +
                                   std::to_string(lmin) + " to " + std::to_string(lmax) + ")");
  F.A_llt.compute(A);

  F.m = E.rows();
  if (E.cols() != F.n)
    throw InvalidArgument("E", "expected m x " + std::to_string(F.n) + ", got " + shape(E.rows(), E.cols()));
  if (F.m > F.n)
    throw InvalidArgument("E", "more constraints (" + std::to_string(F.m) + ") than coordinates (" +
                                   std::to_string(F.n) + ")");
  require_finite("E", E);
  if (F.m > 0) {
    const Eigen::Index r = numerical_rank(E);
    if (r < F.m)
      throw InvalidArgument("E", "the constraint Jacobian has rank " + std::to_string(r) + " < m = " +
                                     std::to_string(F.m) +
                                     " (redundant or dependent constraints: E A^-1 E^T in (A10) is singular)");
  }
  if (F.m == 0) {  // no constraint: nothing to factor (Eigen's solvers reject empty right-hand sides)
    F.Ainv_Et.resize(F.n, 0);
    return F;
  }
  F.Ainv_Et = F.A_llt.solve(Mat(E.transpose()));
  const Mat S = E * F.Ainv_Et;
  F.S_llt.compute(S);
  // Found by hypothesis: with E ~ 1e-270 the entries of E A^-1 E^T underflow to 0 (or
  // overflow for huge E), and every result of (A10)-(A13) would be inf or NaN.
  if (!F.Ainv_Et.allFinite() || !S.allFinite() || F.S_llt.info() != Eigen::Success ||
      !(S.diagonal().minCoeff() > 0.0))
    throw InvalidArgument("E", "E A^-1 E^T of (A10) underflows or overflows in floating point for these "
                               "inputs (rescale the constraints)");
  return F;
}

Mat projector(const Factored& F) {
  const Mat Ainv = F.A_llt.solve(Mat::Identity(F.n, F.n));
  if (F.m == 0) return Ainv;
  Mat P = Ainv - F.Ainv_Et * F.S_llt.solve(Mat(F.Ainv_Et.transpose()));
  return 0.5 * (P + P.transpose());
}

/// E with each row divided by its largest |entry|: the same null space and row rank,
/// without the overflow of squared norms when entries are huge (found by hypothesis:
/// a row (1e-300, 4e-26, 1e300) gave a basis that was not orthonormal).
Mat row_scaled(const Mat& E) {
  Mat Es = E;
  for (Eigen::Index i = 0; i < E.rows(); ++i) {
    const double s = E.row(i).cwiseAbs().maxCoeff();
    if (s > 0.0) Es.row(i) /= s;
  }
  return Es;
}

Mat null_space_basis(const Mat& E, Eigen::Index n) {
  const Eigen::Index m = E.rows();
  if (m == 0) return Mat::Identity(n, n);
  const Eigen::HouseholderQR<Mat> qr(Mat(row_scaled(E).transpose()));
  const Mat Qfull = qr.householderQ() * Mat::Identity(n, n);
  return Qfull.rightCols(n - m).transpose();
}

/// The reduced equation on already validated inputs.
ReducedEquation reduce(const Factored& F, const Mat& A, const Mat& C, const Vec& g, const Mat& E,
                       const Vec& xdd, const Mat& Ep) {
  ReducedEquation R;
  if (Ep.rows() == 0) {
    R.Ep = null_space_basis(E, F.n);
  } else {
    if (Ep.rows() != F.n - F.m || Ep.cols() != F.n)
      throw InvalidArgument("E_p", "expected " + shape(F.n - F.m, F.n) + " (n - m rows), got " +
                                       shape(Ep.rows(), Ep.cols()));
    require_finite("E_p", Ep);
    Mat Estar(F.n, F.n);
    Estar << Ep, E;
    const Eigen::Index r = numerical_rank(Estar);
    if (r < F.n)
      throw InvalidArgument("E_p", "does not complete E: [E_p; E] has rank " + std::to_string(r) +
                                       " < n = " + std::to_string(F.n) + " (A6)");
    R.Ep = Ep;
  }
  R.P = projector(F);
  R.Q = R.Ep * R.P;
  R.QC = R.Q * C;
  R.rhs = R.Q * (A * xdd - g);
  // Found by hypothesis: A ~ 1e-150 with C ~ 1e300 overflows Q C.
  if (!R.P.allFinite() || !R.QC.allFinite() || !R.rhs.allFinite())
    throw InvalidArgument("C", "Q C or Q (A xdd - g) of (3) overflows for these inputs (rescale A, C, g)");
  return R;
}

void check_C(const Mat& C, Eigen::Index n) {
  if (C.rows() != n)
    throw InvalidArgument("C", "expected " + std::to_string(n) + " x k, got " + shape(C.rows(), C.cols()));
  require_finite("C", C);
}

}  // namespace

ConstrainedAccelerations constrained_accelerations(const Mat& A, const Mat& C, const Vec& u,
                                                   const Vec& g, const Mat& E, const Vec& h) {
  const Factored F = factor(A, E);
  check_C(C, F.n);
  require_size("u", u, C.cols(), "one torque per column of C");
  require_size("g", g, F.n, "one generalised force per coordinate");
  require_size("h", h, F.m, "one entry per constraint row of E");
  ConstrainedAccelerations out;
  const Vec Ainv_r = F.A_llt.solve(Vec(C * u + g));  // A^-1 (C u + g), the unconstrained part of (A8)
  if (F.m == 0) {
    out.f.resize(0);
    out.xdd = Ainv_r;
    return out;
  }
  out.f = -F.S_llt.solve(Vec(E * Ainv_r + h));  // (A10)
  out.xdd = Ainv_r + F.Ainv_Et * out.f;         // (A8) with (A10), i.e. (A11)
  if (!out.xdd.allFinite() || !out.f.allFinite())  // found by hypothesis: E ~ 1e-273
    throw InvalidArgument("E", "the accelerations overflow: E A^-1 E^T is too ill-conditioned for "
                               "these inputs (rescale the constraints)");
  return out;
}

Mat constrained_projector(const Mat& A, const Mat& E) { return projector(factor(A, E)); }

Mat complement_basis(const Mat& E) {
  const Eigen::Index n = E.cols();
  if (n == 0) throw InvalidArgument("E", "must have at least one column");
  if (E.rows() > n)
    throw InvalidArgument("E", "more constraints (" + std::to_string(E.rows()) + ") than coordinates (" +
                                   std::to_string(n) + ")");
  require_finite("E", E);
  if (E.rows() > 0 && numerical_rank(row_scaled(E)) < E.rows())
    throw InvalidArgument("E", "the constraint Jacobian must have full row rank to be completed (A6)");
  return null_space_basis(E, n);
}

ReducedEquation reduced_equation(const Mat& A, const Mat& C, const Vec& g, const Mat& E,
                                 const Vec& xdd, const Mat& Ep) {
  const Factored F = factor(A, E);
  check_C(C, F.n);
  require_size("g", g, F.n, "one generalised force per coordinate");
  require_size("xdd", xdd, F.n, "one acceleration per coordinate");
  return reduce(F, A, C, g, E, xdd, Ep);
}

Vec minimum_norm_torque(const Mat& A, const Mat& C, const Vec& g, const Mat& E, const Vec& h,
                        const Vec& xdd) {
  const Factored F = factor(A, E);
  check_C(C, F.n);
  require_size("g", g, F.n, "one generalised force per coordinate");
  require_size("h", h, F.m, "one entry per constraint row of E");
  require_size("xdd", xdd, F.n, "one acceleration per coordinate");
  const double violation = (h + E * xdd).norm();
  if (violation > kConstraintTolerance * (1.0 + E.norm() * xdd.norm() + h.norm()))
    throw InvalidArgument("xdd", "violates the constraint h + E xdd = 0 (A5) by " + std::to_string(violation) +
                                     ": no torque and floor force realise it");
  const Eigen::Index k = C.cols(), r = F.n - F.m;
  if (r == 0) return Vec::Zero(k);  // fully constrained: every torque is absorbed by f
  const ReducedEquation R = reduce(F, A, C, g, E, xdd, Mat());
  const Eigen::Index rank = numerical_rank(R.QC);
  if (rank < r)
    throw InvalidArgument("C", "QC has rank " + std::to_string(rank) + " < n - m = " + std::to_string(r) +
                                   " (k = " + std::to_string(k) +
                                   " torques): the KKT system (27) is singular and not every admissible "
                                   "acceleration can be produced by the torques");
  // (27): rows 0..r-1 are (3), rows r..r+k-1 the stationarity 2u - (QC)^T lambda = 0.
  Mat K = Mat::Zero(k + r, k + r);
  K.topLeftCorner(r, k) = R.QC;
  K.bottomLeftCorner(k, k) = 2.0 * Mat::Identity(k, k);
  K.bottomRightCorner(k, r) = -R.QC.transpose();
  Vec b = Vec::Zero(k + r);
  b.head(r) = R.rhs;
  const Vec sol = Eigen::FullPivLU<Mat>(K).solve(b);
  if (!sol.allFinite())
    throw InvalidArgument("E", "the minimum-norm torque overflows: the KKT system (27) is too "
                               "ill-conditioned for these inputs (rescale the constraints)");
  return sol.head(k);
}

FloorCheck check_floor_conditions(const Vec& f, const std::vector<FloorContact>& contacts, double mu) {
  require_finite("f", f);
  if (!(std::isfinite(mu) && mu >= 0.0)) throw InvalidArgument("mu", "must be finite and >= 0");
  std::vector<bool> used(static_cast<std::size_t>(f.size()), false);
  auto take = [&](int i) {
    if (i < 0 || i >= f.size())
      throw InvalidArgument("contacts", "index " + std::to_string(i) + " outside f (length " +
                                            std::to_string(f.size()) + ")");
    if (used[static_cast<std::size_t>(i)])
      throw InvalidArgument("contacts", "index " + std::to_string(i) + " used twice");
    used[static_cast<std::size_t>(i)] = true;
    return f[i];
  };
  const auto nc = static_cast<Eigen::Index>(contacts.size());
  FloorCheck out;
  out.normal_force.resize(nc);
  out.tangential_force.resize(nc);
  out.friction_margin.resize(nc);
  for (Eigen::Index c = 0; c < nc; ++c) {
    const FloorContact& fc = contacts[static_cast<std::size_t>(c)];
    if (fc.tangential.size() > 2)
      throw InvalidArgument("contacts", "a contact has at most two tangential components");
    const double fn = take(fc.normal);
    double ft2 = 0.0;
    for (int i : fc.tangential) {
      const double ft = take(i);
      ft2 += ft * ft;
    }
    out.normal_force[c] = fn;
    out.tangential_force[c] = std::sqrt(ft2);
    out.friction_margin[c] = mu * fn - out.tangential_force[c];
    if (fn < 0.0) out.unilateral = false;                  // (b.1)
    if (out.friction_margin[c] < 0.0) out.friction = false;  // (b.2)
  }
  return out;
}

}  // namespace stridemap
