#pragma once
// Offscreen (OSMesa) renders of the studio into PNG files, for the headless CLI and tests.
// Same panels and plots as the window.
#include <string>

#include "mpc/qp/mpc_problem.hpp"
#include "mpc/session/session.hpp"
#include "mpc/sim/trace.hpp"

namespace mpc::gui {

struct RenderOptions {
  int width = 1600;         ///< [px]
  int height = 1000;        ///< [px]
  int frames = 3;           ///< frames drawn before the read-back (layout settles after the first)
  double cursor_time = -1;  ///< [s]; < 0: middle of the run
};

/// The studio's whole window for this session, rendered offscreen (OSMesa) into a PNG.
/// Throws mpc::InputError on failure (naming the path or "OSMesa"); an invalid session
/// throws the engine's InputError naming its key path.
void render_session_png(const mpc::Session& session, const std::string& png_path, const RenderOptions& opt = {});

/// Plots only (states vs reference, inputs with bounds, prediction overlay at cursor) of a finished run.
void render_plots_png(const mpc::Trace& trace, const mpc::MpcProblem& problem, const std::string& png_path,
                      const RenderOptions& opt = {});

}  // namespace mpc::gui
