#include "core/interrupt.hpp"

#include <atomic>
#include <mutex>
#include <unordered_set>

namespace stridemap::bindings {

namespace {

/// The Python threads asked to stop; its size, read without the mutex, makes the
/// common case (no thread asked) one relaxed atomic load per poll.
struct ThreadRequests {
  std::mutex mutex;
  std::unordered_set<unsigned long> idents;
  std::atomic<std::size_t> size{0};
};

ThreadRequests& thread_requests() {
  static ThreadRequests requests;
  return requests;
}

}  // namespace

void request_thread_interrupt(unsigned long ident) {
  ThreadRequests& r = thread_requests();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.idents.insert(ident);
  r.size.store(r.idents.size());
}

void clear_thread_interrupt(unsigned long ident) {
  ThreadRequests& r = thread_requests();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.idents.erase(ident);
  r.size.store(r.idents.size());
}

bool thread_interrupt_requested() {
  ThreadRequests& r = thread_requests();
  if (r.size.load(std::memory_order_relaxed) == 0) return false;
  const unsigned long me = PyThread_get_thread_ident();
  std::lock_guard<std::mutex> lock(r.mutex);
  return r.idents.count(me) != 0;
}

SignalPolling::SignalPolling(Workspace& workspace)
    : workspace_(workspace), previous_(workspace.interrupter()) {
  workspace_.set_interrupter(this);
}

SignalPolling::~SignalPolling() { workspace_.set_interrupter(previous_); }

bool SignalPolling::interrupted() {
  if (fired_) return true;
  if (!thread_interrupt_requested()) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() == 0) return false;
  }
  fired_ = true;
  return true;
}

void raise_interrupt() {
  if (PyErr_Occurred() == nullptr) PyErr_SetNone(PyExc_KeyboardInterrupt);
  throw py::error_already_set();
}

void init_interrupt(py::module_& m) {
  m.def("_interrupt_thread", &request_thread_interrupt, py::arg("ident"),
        "Asks the calls running on Python thread `ident` (threading.get_ident()) to raise "
        "KeyboardInterrupt at their next poll, until _clear_thread_interrupt(ident).");
  m.def("_clear_thread_interrupt", &clear_thread_interrupt, py::arg("ident"),
        "Withdraws _interrupt_thread(ident).");
}

}  // namespace stridemap::bindings
