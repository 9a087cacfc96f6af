// The Python module `unislam` (docs/python.md): the evaluation suite, the dataset loaders, the
// synthetic generator and a run, over the same library functions the command-line tool calls.
// Bad input raises ValueError with the tool's message (which names the file); the GIL is
// released while the C++ code works.
#include <pybind11/pybind11.h>

#include "core/status.h"
#include "python/bindings.h"

namespace py = pybind11;

PYBIND11_MODULE(unislam, m) {
  m.doc() = "Uni-SLAM's evaluation suite, dataset loaders, synthetic data and runs (docs/python.md)";
  m.attr("__version__") = UNISLAM_VERSION;
  // InputError is the libraries' "bad input" (a Status turned exception): ValueError, as the
  // tool's exit code 1.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const unislam::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  unislam::python::bind_trajectories(m);
  unislam::python::bind_eval(m);
  unislam::python::bind_images(m);
  unislam::python::bind_datasets(m);
  unislam::python::bind_run(m);
  unislam::python::bind_synth(m);
}
