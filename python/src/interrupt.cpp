#include "interrupt.hpp"

namespace stridemap::bindings {

SignalPolling::SignalPolling(Workspace& workspace)
    : workspace_(workspace), previous_(workspace.interrupter()) {
  workspace_.set_interrupter(this);
}

SignalPolling::~SignalPolling() { workspace_.set_interrupter(previous_); }

bool SignalPolling::interrupted() {
  if (fired_) return true;
  {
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

}  // namespace stridemap::bindings
