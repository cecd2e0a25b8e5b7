#pragma once
/// @file
/// Cooperative interruption of long computations (Ctrl-C in Python, a cancelled
/// batch). The core never sees Python: a caller installs an Interrupter in the
/// Workspace (simulator.hpp) that runs the computation; the simulator polls it
/// from its step loop through Workspace::poll(), which costs a counter increment
/// on most calls and asks the Interrupter at most once per polling interval of
/// wall time. When the Interrupter says stop, poll() throws Interrupted, which
/// unwinds through every analysis routine (it is not a StrideError, so no
/// routine mistakes it for a failed stride and carries on).
#include <stdexcept>

namespace stridemap {

/// Decides whether a running computation must stop.
class Interrupter {
 public:
  virtual ~Interrupter() = default;
  /// True when the computation must stop. Called from the computing thread.
  virtual bool interrupted() = 0;
};

/// Thrown by Workspace::poll() once the installed Interrupter says stop.
class Interrupted : public std::runtime_error {
 public:
  Interrupted() : std::runtime_error("interrupted") {}
};

}  // namespace stridemap
