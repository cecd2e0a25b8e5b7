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

/// Installs, for its lifetime, an Interrupter on a Workspace that asks Python
/// whether a signal handler raised (PyErr_CheckSignals), and restores the
/// previous one afterwards. Construct and destroy with the GIL held.
///
/// Python reports a signal once (the handler's exception stays pending), so the
/// answer is sticky: once interrupted, every later poll says stop, and the
/// caller raises the pending exception even if the computation ended otherwise.
class SignalPolling final : public Interrupter {
 public:
  explicit SignalPolling(Workspace& workspace);
  ~SignalPolling() override;
  SignalPolling(const SignalPolling&) = delete;
  SignalPolling& operator=(const SignalPolling&) = delete;

  bool interrupted() override;
  /// Whether a signal handler raised during the computation.
  bool fired() const { return fired_; }

 private:
  Workspace& workspace_;
  Interrupter* previous_;
  bool fired_ = false;
};

/// Asks the computations that Python thread @p ident (threading.get_ident()) runs
/// to stop, as a Ctrl-C stops the main thread's: its SignalPolling says stop at the
/// next poll and the call raises KeyboardInterrupt. Python runs signal handlers in
/// the main thread only, so this is how a thread pool's workers are interrupted
/// (stridemap.sweep). Sticky until clear_thread_interrupt(ident). Thread-safe.
void request_thread_interrupt(unsigned long ident);
/// Withdraws request_thread_interrupt(ident) (a thread ident is reused once its
/// thread has ended).
void clear_thread_interrupt(unsigned long ident);
/// Whether the calling thread was asked to stop by request_thread_interrupt.
bool thread_interrupt_requested();

/// Raises the Python exception of an interruption (the one the signal handler
/// left pending, else KeyboardInterrupt). Call with the GIL held.
[[noreturn]] void raise_interrupt();

/// Runs f(workspace) on the calling thread's Workspace with the GIL released and
/// Ctrl-C polled. Once a signal handler has raised, its exception (KeyboardInterrupt
/// for Ctrl-C) is what the call raises, whether the computation then stopped with
/// Interrupted, failed otherwise or completed. Every binding that releases the GIL
/// around the core goes through here.
///
/// A thread already asked to stop (request_thread_interrupt) raises at the call's
/// entry: a gait solve makes many calls too short to reach the core's poll, and
/// each of them now stops at once.
template <class F>
auto interruptible(F&& f) -> decltype(f(std::declval<Workspace&>())) {
  if (thread_interrupt_requested()) raise_interrupt();
  Workspace& ws = thread_workspace();
  SignalPolling polling(ws);
  try {
    auto result = [&] {
      py::gil_scoped_release release;
      return f(ws);
    }();
    if (polling.fired()) raise_interrupt();
    return result;
  } catch (const py::error_already_set&) {
    throw;
  } catch (...) {
    if (polling.fired()) raise_interrupt();
    throw;
  }
}

}  // namespace stridemap::bindings
