#include "interrupt.hpp"

namespace stridemap::bindings {

bool PythonSignals::interrupted() {
  py::gil_scoped_acquire gil;
  return PyErr_CheckSignals() != 0;
}

SignalPolling::SignalPolling(Workspace& workspace)
    : workspace_(workspace), previous_(workspace.interrupter()) {
  workspace_.set_interrupter(&signals_);
}

SignalPolling::~SignalPolling() { workspace_.set_interrupter(previous_); }

void raise_interrupt() {
  if (PyErr_Occurred() == nullptr) PyErr_SetNone(PyExc_KeyboardInterrupt);
  throw py::error_already_set();
}

}  // namespace stridemap::bindings
