#pragma once
// Ctrl-C during a call that released the GIL. The core polls the Interrupter of
// the Workspace that runs it (core/interrupt.hpp); the one installed here takes
// the GIL and runs Python's signal handlers, so a SIGINT makes the computation
// throw stridemap::Interrupted, which the binding turns back into the pending
// KeyboardInterrupt once it holds the GIL again.
#include <utility>

#include "bindings.hpp"
#include "stridemap/core/interrupt.hpp"

namespace stridemap::bindings {

/// Asks Python whether a signal handler raised (PyErr_CheckSignals); the
/// exception it raised stays pending for the caller.
class PythonSignals final : public Interrupter {
 public:
  bool interrupted() override;
};

/// Installs PythonSignals on a Workspace for its lifetime and restores the
/// previous Interrupter afterwards. Construct and destroy with the GIL held.
class SignalPolling {
 public:
  explicit SignalPolling(Workspace& workspace);
  ~SignalPolling();
  SignalPolling(const SignalPolling&) = delete;
  SignalPolling& operator=(const SignalPolling&) = delete;

 private:
  Workspace& workspace_;
  Interrupter* previous_;
  PythonSignals signals_;
};

/// Raises the Python exception of an interruption (the one the signal handler
/// left pending, else KeyboardInterrupt). Call with the GIL held.
[[noreturn]] void raise_interrupt();

/// Runs f(workspace) on the calling thread's Workspace with the GIL released and
/// Ctrl-C polled: an interruption raises KeyboardInterrupt (or whatever the
/// signal handler raised) once the GIL is back. Every binding that releases the
/// GIL around the core goes through here.
template <class F>
auto interruptible(F&& f) -> decltype(f(std::declval<Workspace&>())) {
  Workspace& ws = thread_workspace();
  SignalPolling polling(ws);
  try {
    py::gil_scoped_release release;
    return f(ws);
  } catch (const Interrupted&) {
    raise_interrupt();
  }
}

}  // namespace stridemap::bindings
