// One cell of a planned matrix (`unislam matrix run DIR --cell I`, docs/matrix.md, "A cell"): the
// run (resumed from its checkpoint when interrupted) and its evaluations through the pipelines
// behind `unislam eval` (the same files and bytes `eval ... --json` prints), each metrics file
// written atomically, the `done` marker last. Kept beside the commands because the mesh
// evaluation's culling cameras come from apps/unislam/eval_cameras.h.
#include "apps/unislam/matrix_cell.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/unislam/eval_cameras.h"
#include "core/fileutil.h"
#include "core/log.h"
#include "core/log_file.h"
#include "core/parallel.h"
#include "datasets/dataset.h"
#include "datasets/prefetch.h"
#include "eval/depth_pipeline.h"
#include "eval/mesh_pipeline.h"
#include "eval/metric_files.h"
#include "eval/protocol.h"
#include "eval/render_pipeline.h"
#include "eval/result_json.h"
#include "eval/traj_pipeline.h"
#include "slam/system/slam_system.h"

namespace unislam::app {
namespace {
namespace fs = std::filesystem;
using namespace unislam::matrix;

// A step's failure: which step, and why.
struct CellFailure {
  std::string step, message;
};

void ok_or_fail(const Status& s, const std::string& step) {
  if (!s) throw CellFailure{step, s.message()};
}

template <class T>
T value_or_fail(Result<T> r, const std::string& step) {
  if (!r) throw CellFailure{step, r.status().message()};
  return std::move(r).value();
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

// The files `eval traj` compares: the dataset's traj.txt (Replica layout, synthetic sequences)
// with the run's traj.txt, or its groundtruth.txt (TUM layout, timestamps) with the run's
// traj_tum.txt, as docs/own-data.md pairs them.
eval::TrajEvalInputs trajectory_inputs(const std::string& data, const std::string& run) {
  if (fs::exists(data + "/traj.txt")) return {data + "/traj.txt", run + "/traj.txt"};
  if (fs::exists(data + "/groundtruth.txt")) return {data + "/groundtruth.txt", run + "/traj_tum.txt"};
  throw CellFailure{"eval traj", "no ground-truth trajectory in " + data + " (expected traj.txt or groundtruth.txt)"};
}

template <class R>
void write_metric(const std::string& run_dir, eval::MetricKind kind, const Result<R>& r) {
  const std::string step = std::string("eval ") + eval::metric_eval_name(kind);
  if (!r) throw CellFailure{step, r.status().message()};
  ok_or_fail(eval::write_result_json(eval::metric_file_path(run_dir, kind), eval::to_json(*r)), step);
  log_info("matrix: wrote " + eval::metric_file_path(run_dir, kind));
}

void evaluate(const MatrixPlan& plan, const MatrixCell& cell) {
  const std::string data = plan.spec.datasets[cell.dataset].path;
  const std::string& run = cell.run_dir;
  ok_or_fail(ensure_dir(eval::metrics_dir(run)), "metrics folder");
  const std::string culled = eval::metrics_dir(run) + "/culled";
  const bool depth_l1 = std::any_of(plan.spec.evaluations.begin(), plan.spec.evaluations.end(),
                                    [](const MatrixEvaluation& e) { return e.kind == eval::MetricKind::kDepthL1; });
  for (const MatrixEvaluation& e : plan.spec.evaluations) {
    switch (e.kind) {
      case eval::MetricKind::kTraj: {
        // The defaults of `unislam eval traj` (SE(3) alignment, automatic association).
        const eval::TrajEvalInputs in = trajectory_inputs(data, run);
        write_metric(run, e.kind, eval::evaluate_trajectory_files(in, eval::TrajEvalProtocol{}));
        break;
      }
      case eval::MetricKind::kMesh: {
        // As `unislam eval mesh --protocol P --data DATA`; the culled meshes are kept for
        // depth-l1 only, as `unislam demo` does.
        const eval::EvalProtocol p = value_or_fail(eval::protocol_with_overrides(e.protocol, {}), "eval mesh");
        eval::MeshEvalInputs in;
        in.gt_path = data + "/mesh.ply";
        in.rec_path = run + "/mesh.ply";
        if (!fs::exists(in.gt_path)) throw CellFailure{"eval mesh", "no ground-truth mesh " + in.gt_path};
        if (!fs::exists(in.rec_path))
          throw CellFailure{"eval mesh", "no " + in.rec_path + " (the reconstructed mesh is empty)"};
        if (depth_l1) in.save_culled_dir = culled;
        in.cameras = value_or_fail(dataset_culling_cameras(data, "auto"), "eval mesh");
        write_metric(run, e.kind, eval::evaluate_mesh(in, p));
        break;
      }
      case eval::MetricKind::kDepthL1: {
        eval::EvalProtocol p = value_or_fail(eval::protocol_with_overrides(e.protocol, {}), "eval depth-l1");
        if (e.views > 0) p.depth_l1.views = e.views;
        if (!e.unseen) p.depth_l1.use_unseen = false;
        // The views avoid the dataset's unseen points (DATA/unseen.ply) when it has them. A
        // synth: recipe's folder is the matrix's own: its unseen points are made once, as
        // `unislam synth` makes them (the same bytes whichever cell writes them, atomically).
        if (e.unseen && plan.spec.datasets[cell.dataset].synth && !fs::exists(data + "/unseen.ply"))
          value_or_fail(write_dataset_unseen(data, "auto", eval::UnseenOptions{}), "eval depth-l1");
        eval::DepthEvalInputs in{culled + "/gt_culled.ply", culled + "/rec_culled.ply"};
        in.dataset_dir = data;
        write_metric(run, e.kind, eval::evaluate_depth_l1(in, p));
        break;
      }
      case eval::MetricKind::kRender: {
        write_metric(run, e.kind, eval::evaluate_renders({data + "/results", run + "/renders/color", e.every}));
        break;
      }
    }
  }
}

// Under Slurm: "ARRAY_TASK (job RAW)" of this task, and its raw job id recorded in the cell's
// folder, which `matrix status` asks sacct about (the job completion log knows tasks by their
// raw ids only); "" elsewhere.
std::string slurm_task(const CellPaths& p) {
  const char* raw = std::getenv("SLURM_JOB_ID");
  if (!raw || !*raw) return "";
  (void)write_file_atomic(p.dir + "/slurm_job_id", std::string(raw) + "\n");
  const char* array = std::getenv("SLURM_ARRAY_JOB_ID");
  const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
  if (array && task) return std::string(array) + "_" + task + " (job " + raw + ")";
  return std::string("job ") + raw;
}

int attempt_number(const CellPaths& p) {
  int n = 0;
  if (auto t = read_file(p.dir + "/attempts")) n = std::atoi(t->c_str());
  ++n;
  (void)write_file_atomic(p.dir + "/attempts", std::to_string(n) + "\n");
  return n;
}

// A cell that was done before this call: its done marker, or the text line.
int print_done_before(const CellPaths& p, const MatrixCell& cell, int index, bool json) {
  if (json) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(value_or_throw(read_file(p.done)));
    j["state"] = "done before";
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("cell %d (%s): done before\n", index, cell.label.c_str());
  }
  return kExitOk;
}
}  // namespace

int run_matrix_cell(const MatrixPlan& plan, int index, bool json) {
  if (index < 0 || index >= static_cast<int>(plan.cells.size()))
    throw InputError("--cell " + std::to_string(index) + ": expected a cell of " + plan.dir + ", 0 to " +
                     std::to_string(plan.cells.size() - 1));
  const MatrixCell& cell = plan.cells[index];
  const CellPaths p = cell_paths(plan, index);
  ok_or_throw(ensure_dir(p.dir));
  if (fs::exists(p.done)) return print_done_before(p, cell, index, json);
  const CellLock lock(p.lock);
  if (!lock.held()) {
    std::string who;
    if (auto t = read_file(p.running)) who = ": " + *t;
    while (!who.empty() && who.back() == '\n') who.pop_back();
    throw InputError("cell " + std::to_string(index) + " (" + cell.label + ") is being run by another process" + who);
  }
  // Finished while this process waited for nothing: checked under the lock.
  if (fs::exists(p.done)) return print_done_before(p, cell, index, json);
  auto sink = value_or_throw(LogFileSink::open(p.log, /*append=*/true));
  const int attempt = attempt_number(p);
  const std::string slurm = slurm_task(p);
  const std::string who = "pid " + std::to_string(getpid()) + " on " + host_name() +
                          (slurm.empty() ? "" : ", Slurm task " + slurm) + " since " + log_timestamp_now();
  ok_or_throw(write_file_atomic(p.running, who + "\n"));
  std::error_code ec;
  fs::remove(p.failed, ec);
  log_info("matrix: cell " + std::to_string(index) + " (" + cell.label + ") attempt " + std::to_string(attempt) +
           ", " + who);
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<CellFailure> failure;
  try {
    const MatrixDataset& ds = plan.spec.datasets[cell.dataset];
    if (fs::exists(p.ran) && fs::exists(cell.run_dir + "/stats.json")) {
      log_info("matrix: the run finished in an earlier attempt; evaluating it");
    } else {
      // The dataset's options come from the cell's config, so they are resolved before it opens.
      const CellOptions pre = value_or_fail(
          cell_options(plan.spec, cell.run, cell.variant, "synthetic", cell.seed, run_label(plan.spec, cell), 0),
          "options");
      auto src = value_or_fail(open_dataset(ds.path, "auto", pre.dataset), "open " + ds.path);
      const CellOptions o = value_or_fail(cell_options(plan.spec, cell.run, cell.variant, src->type_name(), cell.seed,
                                                       run_label(plan.spec, cell), num_threads()),
                                          "options");
      auto source = make_prefetching_source(std::move(src), 4);
      RunControl control;
      control.resume = plan.spec.resume;
      control.overwrite = !plan.spec.resume;  // a timing study: an interrupted run starts again
      const int total = static_cast<int>(source->size());
      control.on_frame = [&](const FrameReport& r) {
        if (r.frame % 50 == 0 || r.frame + 1 == total)
          log_info("matrix: cell " + std::to_string(index) + " frame " + std::to_string(r.frame + 1) + "/" +
                   std::to_string(total));
      };
      ok_or_fail(ensure_dir(fs::path(cell.run_dir).parent_path().string()), "run folder");
      ok_or_fail(run_slam(o.slam, *source, cell.run_dir, control), "run");
      ok_or_fail(write_file_atomic(p.ran, log_timestamp_now() + "\n"), "ran marker");
    }
    evaluate(plan, cell);
  } catch (const std::exception& e) {  // a broken contract deep inside: a failure of the cell too
    failure = CellFailure{"internal error", e.what()};
  } catch (const CellFailure& f) {
    failure = f;
  }
  if (failure) {
    const CellFailure& f = *failure;
    const std::string msg = "cell " + std::to_string(index) + " (" + cell.label + ") failed in " + f.step + ": " +
                            f.message;
    sink->write_only_to_file(LogLevel::kError, msg);
    (void)write_file_atomic(p.failed, msg + "\nlog: " + p.log + "\n");
    fs::remove(p.running, ec);
    throw InputError(msg + " (log: " + p.log + ")");
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::ordered_json done;
  done["cell"] = index;
  done["label"] = cell.label;
  done["run_dir"] = cell.run_dir;
  done["attempt"] = attempt;
  done["host"] = host_name();
  if (!slurm.empty()) done["slurm"] = slurm;
  done["finished_utc"] = log_timestamp_now();
  done["seconds"] = secs;
  ok_or_throw(write_file_atomic(p.done, done.dump(2) + "\n"));  // the marker of a finished cell, last
  fs::remove(p.running, ec);
  log_info("matrix: cell " + std::to_string(index) + " done in " + format_duration(secs));
  if (json) {
    done["state"] = "done";
    std::printf("%s\n", done.dump().c_str());
  } else {
    std::printf("cell %d (%s): done\n", index, cell.label.c_str());
  }
  return kExitOk;
}

}  // namespace unislam::app
