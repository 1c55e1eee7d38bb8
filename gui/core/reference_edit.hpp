#pragma once
// Editing a session's reference for any model and any kind mpc::reference_kinds() lists, without
// the GUI knowing the kinds: parameters come from mpc::reference_kind_info(), and switching kind
// keeps what fits and picks driven states that make_reference accepts.
#include <string>
#include <vector>

#include "mpc/sim/reference.hpp"

namespace mpc::gui {

/// What the tuning panel shows for a kind: the engine's description (mpc::reference_kind_info())
/// and which of `state`, `states`, `file` the kind reads.
struct ReferenceKindUi {
  std::string kind;
  std::string drives;                      ///< engine's wording ("state", "states: 2 states (x, y) ...")
  std::string summary;                     ///< r(t) in words
  std::vector<ReferenceParamInfo> params;  ///< name, unit, required, description
  bool uses_state = false;                 ///< drives one state (`state`)
  bool uses_states = false;                ///< drives several states (`states`)
  bool uses_file = false;                  ///< reads a CSV file (`file`)
  bool known = false;                      ///< the engine knows the kind
  std::vector<std::string> required() const;
};

/// The kind as the engine describes it (known = false for an unknown kind).
ReferenceKindUi reference_kind_ui(const std::string& kind);

/// A configuration of `kind` built from `from`: parameters of the same name and the driven
/// state(s) are kept where the new kind takes them, required parameters are added (1.0 unless
/// `from` has them), and the driven states are chosen so make_reference accepts the result when
/// any choice does (position-like states x, y, z first). `base` and `file` are kept.
ReferenceConfig switch_reference_kind(const ReferenceConfig& from, const std::string& kind,
                                      const std::vector<std::string>& state_names, int nu,
                                      const std::string& source_dir = "");

/// True when make_reference accepts `config` for these states ("" in `error`), else the message.
bool reference_accepted(const ReferenceConfig& config, const std::vector<std::string>& state_names, int nu,
                        const std::string& source_dir, std::string* error = nullptr);

}  // namespace mpc::gui
