#pragma once
/// @file
/// Phases of a hybrid system: a vector field (or a closed-form flow) and the
/// guards that are active while the system is in the phase.
#include <string>
#include <vector>

#include "stridemap/core/errors.hpp"
#include "stridemap/core/types.hpp"

namespace stridemap {

class Guard;

/// A continuous phase xdot = f(x, p) with Jacobians df/dx, df/dp.
///
/// A phase may in addition provide its flow in closed form (the ballistic flight
/// does); the simulator then evaluates the flow and finds the event times by a
/// safeguarded scalar root solve on h(phi(t, x0, p)) instead of integrating.
class Phase {
 public:
  Phase(std::string name, std::vector<int> guards, StrideStatus timeout_status)
      : name_(std::move(name)), guards_(std::move(guards)), timeout_status_(timeout_status) {}
  virtual ~Phase() = default;
  Phase(const Phase&) = delete;
  Phase& operator=(const Phase&) = delete;

  const std::string& name() const { return name_; }
  /// Indices (into the system's guard table) of the guards watched in this phase,
  /// in priority order: when several fire at the same instant they are applied in
  /// this order (failure guards always first).
  const std::vector<int>& guards() const { return guards_; }
  /// The failure reported when the phase exceeds its maximum duration
  /// (kNoTouchdown for flights, kNoLiftoff for stances).
  StrideStatus timeout_status() const { return timeout_status_; }

  /// Vector field f(x, p).
  virtual void vector_field(const CRef& x, const CRef& p, VRef f) const = 0;

  /// A plain function giving the same values as vector_field() on contiguous
  /// arrays x (nx), p (np) and f (nx), with the phase as its first argument.
  using FieldKernel = void (*)(const Phase& phase, const double* x, const double* p, double* f);
  /// The phase's field kernel, or null (the default): the simulator's
  /// integration loop calls it instead of vector_field() when there is one (no
  /// virtual call, no Eigen::Ref views per evaluation).
  FieldKernel field_kernel() const { return field_kernel_; }
  /// Jacobians df/dx (nx x nx) and df/dp (nx x np).
  virtual void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const = 0;
  /// df/dx and the columns @p columns of df/dp (the other columns of @p fp may be
  /// left as they were): what the variational equations need, whose term f_p S_p
  /// involves only the parameters that vary (the nonzero rows of S_p). The
  /// default computes every column (jacobians()); a model whose Jacobians cost
  /// per parameter (automatic differentiation) overrides it.
  virtual void jacobians_for_columns(const CRef& x, const CRef& p, const std::vector<int>& columns,
                                     MRef fx, MRef fp) const {
    (void)columns;
    jacobians(x, p, fx, fp);
  }
  /// The variational right-hand side dSx = f_x Sx + f_p Sp for the @p nc columns of
  /// Sx (nx x nc, column-major) and the rows @p active of Sp (np x nc; its other
  /// rows are zero), into dSx (nx x nc, column-major), computed directly as nc
  /// directional derivatives of f (forward AD seeded with the columns of S instead
  /// of the nx + active.size() Jacobian columns). Returns false, the default, when
  /// the phase does not provide it; the simulator then forms f_x and the columns of
  /// f_p (jacobians_for_columns()).
  virtual bool variational_product(const CRef& x, const CRef& p, int nc, const double* Sx, const Mat& Sp,
                                   const std::vector<int>& active, double* dSx) const {
    (void)x, (void)p, (void)nc, (void)Sx, (void)Sp, (void)active, (void)dSx;
    return false;
  }

  /// The number nq of leading components of the vector field that are the
  /// state's own rates, f_i(x, p) = x_{nq + i} for i < nq (a mechanical state
  /// ordered positions then velocities); 0 when there are none. The simulator's
  /// variational products skip those rows of f_x S (they copy rows of S).
  virtual int kinematic_rows() const { return 0; }
  /// True when, besides those kinematic rows, the field depends on the positions
  /// x_0 .. x_{nq-1} alone (nq = kinematic_rows(), the state of size 2 nq): the
  /// forces of a mechanism without damping. Rows nq.. of f_x are then zero in the
  /// rate columns nq.., and the simulator's variational products skip them. The
  /// default is false; the derivative factory checks a true claim against the
  /// Jacobians (test_derivatives.cpp).
  virtual bool forces_depend_on_positions_only() const { return false; }

  /// True when flow() and flow_jacobians() give the exact flow.
  virtual bool has_closed_form() const { return false; }
  /// Closed-form flow x(t) = phi(t, x0, p).
  virtual void flow(double t, const CRef& x0, const CRef& p, VRef x) const;
  /// Jacobians of the closed-form flow with respect to x0 and p.
  virtual void flow_jacobians(double t, const CRef& x0, const CRef& p, MRef dx0, MRef dp) const;
  /// An upper bound of |d^2 h / dt^2| along the closed-form flow from x0 over
  /// [0, t_max], used to step safely towards the first zero of guard @p g.
  virtual double guard_curvature_bound(const Guard& g, const CRef& x0, const CRef& p,
                                       double t_max) const;

 protected:
  /// Declares the field kernel; it must give exactly what vector_field() gives.
  void set_field_kernel(FieldKernel kernel) { field_kernel_ = kernel; }

 private:
  FieldKernel field_kernel_ = nullptr;
  std::string name_;
  std::vector<int> guards_;
  StrideStatus timeout_status_;
};

}  // namespace stridemap
