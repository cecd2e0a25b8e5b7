#pragma once
/// @file
/// One helper that checks every SUNDIALS return code and names the call.
#include <string>

namespace stridemap {

/// Throws IntegratorError "<call> failed: <flag name> (<flag>)[: detail]" when
/// @p flag < 0. @p detail carries the message recorded by the error handler.
void check_sundials(int flag, const char* call, const char* flag_name,
                    const std::string& detail = "");

}  // namespace stridemap
