#pragma once
/// @file
/// Typed failures of the stridemap core.
///
/// A stride that cannot be completed throws a subclass of StrideError carrying
/// the phase, the time and the state at which it failed. Invalid inputs throw
/// InvalidArgument naming the offending argument. The Python layer maps each
/// class to an exception of the same name (StrideError subclasses, ValueError).
#include <stdexcept>
#include <string>

#include "stridemap/core/types.hpp"

namespace stridemap {

/// Status codes reported per sample by batch calls (and carried by StrideError).
enum class StrideStatus : int {
  kOk = 0,
  kFell = 1,               ///< a hip or the torso reached the ground
  kNoTouchdown = 2,        ///< a flight phase exceeded its maximum time
  kNoLiftoff = 3,          ///< a stance phase exceeded its maximum time
  kIntegratorFailure = 4,  ///< SUNDIALS (or the scalar root solver) failed
  kInvalidState = 5,       ///< non-finite input or a state outside the section's domain
  kSectionNotReached = 6,  ///< too many events before the section was reached
  kConstraintViolated = 7, ///< a model constraint (e.g. no double stance) was violated
  kInvalidParameter = 8,   ///< batch only: the sample's parameters (alpha row) are invalid
  kCancelled = 9,          ///< batch only: the sample was not (fully) evaluated, the batch was cancelled
};

/// Number of status codes (the codes are 0 ... kNumStatus - 1).
constexpr int kNumStatus = 10;

/// Human-readable name of a status code.
const char* status_name(StrideStatus s);

/// Base class of every failed stride.
class StrideError : public std::runtime_error {
 public:
  StrideError(StrideStatus status, const std::string& what, std::string phase, double time,
              Vec state);
  StrideStatus status() const { return status_; }
  const std::string& phase() const { return phase_; }
  double time() const { return time_; }
  const Vec& state() const { return state_; }
  /// Throws the subclass of StrideError that matches @p status.
  [[noreturn]] static void raise(StrideStatus status, const std::string& what,
                                 const std::string& phase, double time, const Vec& state);
  /// Throws this error again (its subclass, phase, time and state) with @p note
  /// appended to its message.
  [[noreturn]] void raise_with_note(const std::string& note) const;

  /// Tag of the constructor that takes an already composed message (for
  /// raise_with_note()).
  struct Composed {};
  StrideError(Composed, StrideStatus status, const std::string& message, std::string phase,
              double time, Vec state);


 private:
  StrideStatus status_;
  std::string phase_;
  double time_;
  Vec state_;
};

#define STRIDEMAP_DECLARE_STRIDE_ERROR(Name)                                     \
  class Name : public StrideError {                                              \
   public:                                                                       \
    using StrideError::StrideError;                                              \
  };
STRIDEMAP_DECLARE_STRIDE_ERROR(FallError)
STRIDEMAP_DECLARE_STRIDE_ERROR(NoTouchdownError)
STRIDEMAP_DECLARE_STRIDE_ERROR(NoLiftoffError)
STRIDEMAP_DECLARE_STRIDE_ERROR(IntegratorError)
STRIDEMAP_DECLARE_STRIDE_ERROR(InvalidStateError)
STRIDEMAP_DECLARE_STRIDE_ERROR(SectionNotReachedError)
STRIDEMAP_DECLARE_STRIDE_ERROR(ConstraintViolationError)
#undef STRIDEMAP_DECLARE_STRIDE_ERROR

/// An argument (parameter, gain, size, option) is invalid. The message starts
/// with the argument's name. Mapped to Python's ValueError.
class InvalidArgument : public std::invalid_argument {
 public:
  InvalidArgument(const std::string& name, const std::string& why)
      : std::invalid_argument(name + ": " + why), name_(name) {}
  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

/// A value for an InvalidArgument message: up to 10 significant digits, exponent form
/// for large and small magnitudes (-1e+300, 1e-07, nan), unlike std::to_string's fixed
/// six decimals (which print 1e-7 as 0.000000 and 1e300 with 300 digits).
std::string format_value(double v);

/// A numerical routine (Newton, NLopt, Riccati) failed to converge. Mapped to
/// Python's RuntimeError subclass ConvergenceError.
class ConvergenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace stridemap
