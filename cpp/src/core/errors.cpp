#include "stridemap/core/errors.hpp"

#include <sstream>
#include <utility>

namespace stridemap {

const char* status_name(StrideStatus s) {
  switch (s) {
    case StrideStatus::kOk: return "ok";
    case StrideStatus::kFell: return "fell";
    case StrideStatus::kNoTouchdown: return "no_touchdown";
    case StrideStatus::kNoLiftoff: return "no_liftoff";
    case StrideStatus::kIntegratorFailure: return "integrator_failure";
    case StrideStatus::kInvalidState: return "invalid_state";
    case StrideStatus::kSectionNotReached: return "section_not_reached";
    case StrideStatus::kConstraintViolated: return "constraint_violated";
    case StrideStatus::kInvalidParameter: return "invalid_parameter";
    case StrideStatus::kCancelled: return "cancelled";
  }
  return "unknown";
}

std::string format_value(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

namespace {
std::string compose(const std::string& what, const std::string& phase, double time,
                    const Vec& state) {
  std::ostringstream os;
  os.precision(10);
  os << what;
  if (!phase.empty()) os << " [phase " << phase << ", t = " << time << " s";
  if (state.size() > 0) {
    os << ", state = (";
    for (Eigen::Index i = 0; i < state.size(); ++i) os << (i ? ", " : "") << state[i];
    os << ")";
  }
  if (!phase.empty()) os << "]";
  return os.str();
}
}  // namespace

StrideError::StrideError(StrideStatus status, const std::string& what, std::string phase,
                         double time, Vec state)
    : std::runtime_error(compose(what, phase, time, state)),
      status_(status),
      phase_(std::move(phase)),
      time_(time),
      state_(std::move(state)) {}

StrideError::StrideError(Composed, StrideStatus status, const std::string& message,
                         std::string phase, double time, Vec state)
    : std::runtime_error(message),
      status_(status),
      phase_(std::move(phase)),
      time_(time),
      state_(std::move(state)) {}

void StrideError::raise_with_note(const std::string& note) const {
  const std::string m = std::string(what()) + note;
  const Composed c;
  switch (status_) {
    case StrideStatus::kFell: throw FallError(c, status_, m, phase_, time_, state_);
    case StrideStatus::kNoTouchdown: throw NoTouchdownError(c, status_, m, phase_, time_, state_);
    case StrideStatus::kNoLiftoff: throw NoLiftoffError(c, status_, m, phase_, time_, state_);
    case StrideStatus::kIntegratorFailure: throw IntegratorError(c, status_, m, phase_, time_, state_);
    case StrideStatus::kInvalidState: throw InvalidStateError(c, status_, m, phase_, time_, state_);
    case StrideStatus::kSectionNotReached:
      throw SectionNotReachedError(c, status_, m, phase_, time_, state_);
    case StrideStatus::kConstraintViolated:
      throw ConstraintViolationError(c, status_, m, phase_, time_, state_);
    case StrideStatus::kOk:
    case StrideStatus::kInvalidParameter:
    case StrideStatus::kCancelled: break;
  }
  throw StrideError(c, status_, m, phase_, time_, state_);
}

void StrideError::raise(StrideStatus status, const std::string& what, const std::string& phase,
                        double time, const Vec& state) {
  switch (status) {
    case StrideStatus::kFell: throw FallError(status, what, phase, time, state);
    case StrideStatus::kNoTouchdown: throw NoTouchdownError(status, what, phase, time, state);
    case StrideStatus::kNoLiftoff: throw NoLiftoffError(status, what, phase, time, state);
    case StrideStatus::kIntegratorFailure: throw IntegratorError(status, what, phase, time, state);
    case StrideStatus::kInvalidState: throw InvalidStateError(status, what, phase, time, state);
    case StrideStatus::kSectionNotReached:
      throw SectionNotReachedError(status, what, phase, time, state);
    case StrideStatus::kConstraintViolated:
      throw ConstraintViolationError(status, what, phase, time, state);
    case StrideStatus::kOk:
    case StrideStatus::kInvalidParameter:
    case StrideStatus::kCancelled: break;
  }
  throw StrideError(status, what, phase, time, state);
}

}  // namespace stridemap
