// The parts of the Python module `unislam` (docs/python.md), one source file per concern; each
// bind_* adds its functions to the module, module.cpp calls them all.
#pragma once

#include <pybind11/pybind11.h>

namespace unislam::python {

void bind_trajectories(pybind11::module_& m);  // trajectories.cpp: read_trajectory, write_trajectory
void bind_eval(pybind11::module_& m);          // eval.cpp: unislam.eval.traj|mesh|depth_l1|render
void bind_images(pybind11::module_& m);        // images.cpp: psnr, ssim, ms_ssim
void bind_datasets(pybind11::module_& m);      // datasets.cpp: open_dataset, Dataset, Frame
void bind_run(pybind11::module_& m);           // run.cpp: run
void bind_synth(pybind11::module_& m);         // synth.cpp: synth, synth_scenes

}  // namespace unislam::python
