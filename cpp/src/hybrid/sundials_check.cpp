#include "stridemap/hybrid/sundials_check.hpp"

#include "stridemap/core/errors.hpp"

namespace stridemap {

void check_sundials(int flag, const char* call, const char* flag_name, const std::string& detail) {
  if (flag >= 0) return;
  std::string msg = std::string(call) + " failed: " + (flag_name ? flag_name : "?") + " (" +
                    std::to_string(flag) + ")";
  if (!detail.empty()) msg += ": " + detail;
  throw IntegratorError(StrideStatus::kIntegratorFailure, msg, "", 0.0, Vec());
}

}  // namespace stridemap
