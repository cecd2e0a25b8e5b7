#pragma once
/// @file
/// Discrete-time LQR on a linearised return map z[k+1] = A z[k] + B u[k].
#include "stridemap/core/types.hpp"

namespace stridemap {

struct DlqrResult {
  Mat K;  ///< gain, u = -K z
  Mat P;  ///< stabilising solution of the discrete algebraic Riccati equation
  Eigen::VectorXcd closed_loop_eigenvalues;  ///< of A - B K
};

/// Minimises sum z'Qz + u'Ru. P solves P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q,
/// computed by the structure-preserving doubling algorithm:
///   W = I + G_k H_k, A_{k+1} = A_k W^-1 A_k, G_{k+1} = G_k + A_k W^-1 G_k A_k',
///   H_{k+1} = H_k + A_k' H_k W^-1 A_k, from A_0 = A, G_0 = B R^-1 B', H_0 = Q,
/// with H_k -> P quadratically; K = (R + B'PB)^-1 B'PA. Throws InvalidArgument
/// for inconsistent sizes, Q not symmetric positive semi-definite or R not
/// positive definite, and ConvergenceError if (A, B) is not stabilisable.
DlqrResult dlqr(const Mat& A, const Mat& B, const Mat& Q, const Mat& R);

}  // namespace stridemap
