#pragma once
// Session values by key path, the way the session file writes them:
//   controller.horizon              controller.Q[0]            controller.Q[1][1]
//   model.parameters.cart_mass      reference.amplitude        reference.size
//   simulation.duration             controller.solver.settings.rho
//   controller.bounds.state_max[1]  estimator.kind             controller.solver.name
// A key path is the mapping keys from the top of the file joined by '.', with [i] for entry i
// of a list and [i][j] for row i, column j of a matrix written as rows.
//
// A value is YAML text as it follows "key: " in the file: "0.5", "20", "-.inf", "true", "kf",
// "[1000, 0.1, 3, 0.1]". An empty value removes the key, so an optional key takes its default.
//
// Setting a value writes it into the session's YAML tree and reads the whole tree again, so
// every key of the session format can be set and a bad key or value gets the error a file
// with it would get. Errors are InputErrors whose where() is the key path:
//   controller.horzon: unknown key; expected one of dt, horizon, Q, QN, R, bounds, ...
//   controller.Q[7]: index out of range: controller.Q has 4 entries
//   controller.horizon: expected an integer, got '1.5'
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "mpc/session/session.hpp"

namespace mpc {

/// One step of a key path: a mapping key, or (when `key` is empty) a list index.
struct KeyStep {
  std::string key;
  std::size_t index = 0;
};

/// "controller.Q[1][1]" -> controller, Q, [1], [1]. Throws InputError(where) for an empty path
/// or key, an unclosed '[', an index that is not a number or text after ']' other than '.' or
/// '['; `where` defaults to the path itself.
std::vector<KeyStep> parse_key_path(const std::string& path, const std::string& where = "");

/// A key of a session and its value.
struct SessionKey {
  std::string path;   ///< "controller.Q[0]", "model.parameters.cart_mass", "controller.bounds.input_min"
  std::string value;  ///< YAML text as the file writes it; "" when the session leaves the key unset
};

/// Every key of `s` that can be set, in the order of the file: one entry per value (per list
/// entry; per matrix entry of a full matrix), every parameter of its model, every setting of its
/// solver and every parameter of its reference kind. Keys the session leaves unset (model
/// parameters at their defaults, optional lists such as controller.bounds.input_min) are listed
/// whole, with value "".
std::vector<SessionKey> session_keys(const Session& s);

/// The value at `path` as YAML text (a list as "[a, b, c]", a matrix as rows "[[a, b], [c, d]]";
/// "" when unset). Throws InputError(path) for a key the session format does not have (naming
/// the keys it has there), an index out of range, or a mapping (naming its keys).
std::string get_session_value(const Session& s, const std::string& path);

/// Sets the value at `path` (see SessionEditor::set) and validates the session as a file is
/// validated; `s` is unchanged when it throws.
void set_session_value(Session& s, const std::string& path, const std::string& value);

/// A session's YAML tree, edited key by key and read once at the end: for values that only fit
/// together (model.name with weights of the new size; estimator.measured with its noise list),
/// and for editing a file's own text (its keys as written, defaults left out).
class SessionEditor {
 public:
  /// The text of a session file; `source` names it in messages. Throws InputError(source) when
  /// the text is not YAML or not a mapping.
  explicit SessionEditor(const std::string& yaml_text, const std::string& source = "session");
  /// The canonical text of `s` (session_to_yaml). Setting controller.solver.name then selects
  /// that solver with the settings `s` holds for it (set the name before its settings).
  explicit SessionEditor(const Session& s);
  SessionEditor(const SessionEditor& other);
  SessionEditor& operator=(const SessionEditor& other);
  SessionEditor(SessionEditor&&) noexcept;
  SessionEditor& operator=(SessionEditor&&) noexcept;
  ~SessionEditor();

  /// Writes `value` at `path`. Mapping keys on the way are created (whether the session format
  /// has them is checked when the session is read); list indices must exist. A weight (Q, QN,
  /// R) addressed by row and column is written as a full matrix, and an off-diagonal entry with
  /// its mirror, since weights are symmetric. Throws InputError(path) for a bad path, a value
  /// that is not YAML, a path through a value or a list, an index out of range, and a list or
  /// mapping replaced by a single value.
  void set(const std::string& path, const std::string& value);

  /// The edited session, read and validated as parse_session reads a file, and its reference
  /// parameters checked against the reference kind. From text, messages name `source` (default:
  /// the editor's) and the position in the edited text; from a Session, messages have no
  /// position and the result keeps the session's source_dir and the settings of the solvers it
  /// does not select.
  Session session(const std::string& source = "") const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

}  // namespace mpc
