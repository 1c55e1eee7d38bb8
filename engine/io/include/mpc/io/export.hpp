#pragma once
// Exporters: the tuned controller as a robot would load it. Each records the model, dt, N,
// discrete A, B, c, weights, bounds, the solver settings and the project version.
#include <string>
#include <vector>

#include "mpc/sim/scenario.hpp"

namespace mpc {

enum class ExportFormat { ros_yaml, c_header, json };
/// "ros-yaml" | "c-header" | "json"; throws InputError("--format") otherwise.
ExportFormat parse_export_format(const std::string& name);
/// The names parse_export_format accepts, in the order above.
std::vector<std::string> export_format_names();
/// Inverse of parse_export_format ("ros-yaml", ...).
std::string export_format_name(ExportFormat f);
/// Conventional file extension, with the dot: ".yaml", ".h", ".json".
std::string export_file_extension(ExportFormat f);

/// Bounds at or beyond this magnitude are unbounded; the YAML and C exports write ±infinity
/// as ±kExportInfinity (the same convention as the QP exchange files).
inline constexpr double kExportInfinity = 1e20;

struct ExportOptions {
  /// C header: prefix of every identifier (mpc_A) and, upper-cased, of every macro (MPC_NX).
  /// Characters that cannot appear in a C identifier become '_'.
  std::string c_prefix = "mpc";
  /// ROS YAML: top-level node name the parameters belong to ("/**" matches every node).
  std::string ros_node = "mpc_controller";
};

/// All exporters throw InputError("export.<field>") if the scenario is inconsistent (sizes
/// that do not match nx/nu, non-finite matrix entries, NaN bounds, dt ≤ 0, N < 1). Bounds
/// vectors left empty are written as unbounded.

/// ROS 2 parameter file: <node>: ros__parameters: ...; matrices as flat row-major lists with
/// <name>_rows / <name>_cols; every real written with a decimal point so ROS types it double.
std::string export_ros_yaml(const Scenario& s, const ExportOptions& options = {});
/// Plain C99 header, no dependencies: #defines for sizes, static const double arrays (row-major).
std::string export_c_header(const Scenario& s, const ExportOptions& options = {});
/// One JSON object; matrices as arrays of rows, infinite bounds as null.
std::string export_json(const Scenario& s, const ExportOptions& options = {});
std::string export_controller(const Scenario& s, ExportFormat f, const ExportOptions& options = {});

}  // namespace mpc
