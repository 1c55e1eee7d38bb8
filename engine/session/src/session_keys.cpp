// Session values by key path (mpc/session/session_keys.hpp): a session's YAML tree edited at
// a key path and read again as a whole, and the keys of the format listed for a session.
//
// [SECTION] Key paths
// [SECTION] The keys of the format
// [SECTION] Writing into the tree
// [SECTION] SessionEditor
// [SECTION] Values of a Session
#include "mpc/session/session_keys.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <optional>

#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"
#include "session_yaml.hpp"

namespace mpc {

using namespace session_yaml;

// -----------------------------------------------------------------------------------------
// [SECTION] Key paths
// -----------------------------------------------------------------------------------------

std::vector<KeyStep> parse_key_path(const std::string& path, const std::string& where) {
  std::vector<KeyStep> out;
  std::size_t i = 0;
  auto bad = [&](const std::string& why) {
    throw InputError(where.empty() ? path : where,
                     "bad key path '" + path + "': " + why +
                         " (write it like reference.size, controller.Q[0], model.parameters.cart_mass)");
  };
  if (path.empty()) bad("empty");
  while (i < path.size()) {
    const std::size_t end = path.find_first_of(".[", i);
    const std::string key = path.substr(i, end == std::string::npos ? std::string::npos : end - i);
    if (key.empty()) bad("empty key at position " + std::to_string(i + 1));
    out.push_back({key, 0});
    i = end == std::string::npos ? path.size() : end;
    while (i < path.size() && path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos) bad("unclosed '['");
      std::size_t index = 0;
      const char* first = path.data() + i + 1;
      const char* last = path.data() + close;
      const auto r = std::from_chars(first, last, index);
      if (first == last || r.ec != std::errc() || r.ptr != last) bad("index must be a number");
      out.push_back({"", index});
      i = close + 1;
    }
    if (i < path.size()) {
      if (path[i] != '.') bad("expected '.' or '[' after ']'");
      ++i;
      if (i == path.size()) bad("ends with '.'");
    }
  }
  return out;
}

namespace {

bool is_index(const KeyStep& step) { return step.key.empty(); }

/// How a node looks in messages about its shape ("a list of 4", "a mapping", "'0.1'").
std::string shape(const YAML::Node& node) {
  if (node.IsDefined() && node.IsSequence()) return "a list of " + std::to_string(node.size());
  return describe(node);
}

/// The value of a scalar or list node as the file writes it: text that was quoted is quoted
/// again, lists are written in flow style.
std::string node_text(const YAML::Node& node) {
  if (node.IsSequence()) {
    std::string out = "[";
    for (std::size_t i = 0; i < node.size(); ++i) out += (i ? ", " : "") + node_text(node[i]);
    return out + "]";
  }
  return node.Tag() == "!" ? format_string(node.Scalar()) : node.Scalar();
}

YAML::Node parse_value(const std::string& text, const std::string& path) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path, std::string("value is not valid YAML: ") + e.what());
  }
}

/// The weights (controller.Q, QN, R) are addressed as matrices by row and column.
bool is_weight_entry(const std::vector<KeyStep>& steps) {
  return steps.size() == 4 && steps[0].key == "controller" &&
         (steps[1].key == "Q" || steps[1].key == "QN" || steps[1].key == "R") && is_index(steps[2]) &&
         is_index(steps[3]);
}

/// A weight written as its diagonal, rewritten as rows (zeros off the diagonal), so that a
/// row and column address it.
void weight_as_rows(YAML::Node root, const std::string& key) {
  if (!root["controller"].IsMap()) return;
  YAML::Node w = root["controller"][key];
  if (!w.IsSequence()) return;
  for (std::size_t i = 0; i < w.size(); ++i)
    if (!w[i].IsScalar()) return;
  YAML::Node rows(YAML::NodeType::Sequence);
  for (std::size_t i = 0; i < w.size(); ++i) {
    YAML::Node row(YAML::NodeType::Sequence);
    for (std::size_t j = 0; j < w.size(); ++j) row.push_back(i == j ? YAML::Clone(w[i]) : YAML::Node(std::string("0")));
    rows.push_back(row);
  }
  root["controller"][key] = rows;
}

// -----------------------------------------------------------------------------------------
// [SECTION] The keys of the format
// -----------------------------------------------------------------------------------------

const ReferenceKindInfo* find_reference_kind(const std::string& kind) {
  for (const ReferenceKindInfo& k : reference_kind_info())
    if (k.kind == kind) return &k;
  return nullptr;
}

/// The keys of the mapping at `path` in session `s`, in the order of the file; nullopt when the
/// format has no mapping at `path`.
std::optional<std::vector<std::string>> mapping_keys(const std::string& path, const Session& s) {
  if (path.empty()) return kTopKeys;
  if (path == "model") {
    if (s.model_kind == "linear") return kLinearModelKeys;
    if (s.model_kind == "nonlinear") return kNonlinearModelKeys;
    return kModelKeys;
  }
  if (path == "model.parameters") {
    try {
      return parameter_names(*session_model(s));
    } catch (const InputError&) {
      return std::vector<std::string>{};
    }
  }
  if (path == "controller") return kControllerKeys;
  if (path == "controller.bounds") return kBoundsKeys;
  if (path == "controller.solver") return kSolverKeys;
  if (path == "controller.solver.settings") {
    std::vector<std::string> keys;
    for (const SettingInfo& info : solver_settings(s.controller.solver)) keys.push_back(info.name);
    return keys;
  }
  if (path == "controller.fallback") return kFallbackKeys;
  if (path == "reference") {
    std::vector<std::string> keys = kReferenceFixedKeys;
    if (const ReferenceKindInfo* kind = find_reference_kind(s.reference.kind)) {
      for (const std::string& p : kind->param_names()) keys.push_back(p);
    }
    for (const auto& [name, value] : s.reference.params)
      if (std::find(keys.begin(), keys.end(), name) == keys.end()) keys.push_back(name);
    return keys;
  }
  if (path == "estimator") return kEstimatorKeys;
  if (path == "estimator.log") return kLogKeys;
  if (path == "simulation") return kSimulationKeys;
  if (path == "simulation.disturbance") return kDisturbanceKeys;
  return std::nullopt;
}

/// Whether the listing shows a reference key the session leaves unset: the driven state(s)
/// and the file only for the kinds that read them.
bool lists_unset_reference_key(const std::string& key, const ReferenceConfig& r) {
  const ReferenceKindInfo* kind = find_reference_kind(r.kind);
  const std::string drives = kind != nullptr ? kind->drives : std::string();
  if (key == "state") return drives == "state";
  if (key == "states") return drives.rfind("states", 0) == 0;
  if (key == "file") return drives == "file";
  return true;
}

/// Parameters of a known reference kind must be the kind's (make_reference's rule, checked
/// when the value is set rather than when the run starts).
void check_reference_parameters(const ReferenceConfig& r) {
  const ReferenceKindInfo* kind = find_reference_kind(r.kind);
  if (kind == nullptr) return;  // an unknown kind is make_reference's error, with the known kinds
  const std::vector<std::string> names = kind->param_names();
  for (const auto& [key, value] : r.params) {
    if (std::find(names.begin(), names.end(), key) != names.end()) continue;
    throw InputError("reference." + key,
                     "not a parameter of kind '" + r.kind + "'" +
                         (names.empty() ? std::string(" (it takes none)") : "; expected: " + join(names)));
  }
}

// -----------------------------------------------------------------------------------------
// [SECTION] Writing into the tree
// -----------------------------------------------------------------------------------------

/// A list or mapping is replaced only by a value of its kind (or removed by an empty value).
void check_replaced(const YAML::Node& old, const YAML::Node& value, const std::string& at) {
  if (value.IsNull()) return;
  if (old.IsMap() && !value.IsMap()) {
    std::vector<std::string> keys;
    for (auto it = old.begin(); it != old.end(); ++it) keys.push_back(it->first.Scalar());
    throw InputError(at, "is a mapping (" + join(keys) + "); set one of its values (" + at + "." +
                             (keys.empty() ? std::string("<key>") : keys.front()) + ")");
  }
  if (old.IsSequence() && !value.IsSequence()) {
    throw InputError(at, "is " + shape(old) + "; set one entry (" + at + "[0]) or the whole list ([...])");
  }
}

/// Writes `value` at `steps` under `root`. Mapping keys on the way are created; list indices
/// must exist.
void write_at(YAML::Node root, const std::vector<KeyStep>& steps, const YAML::Node& value) {
  YAML::Node cur;
  cur.reset(root);
  std::string at;
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const KeyStep& st = steps[s];
    const bool last = s + 1 == steps.size();
    YAML::Node next;
    if (!is_index(st)) {
      if (cur.IsSequence()) throw InputError(at, "is a list; index it (" + at + "[0]) instead of ." + st.key);
      if (cur.IsScalar()) throw InputError(at, "is a value (" + describe(cur) + "), it has no key '" + st.key + "'");
      at = child_path(at, st.key);
      if (last) {
        check_replaced(cur[st.key], value, at);
        cur[st.key] = YAML::Clone(value);
        return;
      }
      if (!present(cur[st.key])) {
        if (is_index(steps[s + 1])) {
          throw InputError(index_path(at, steps[s + 1].index),
                           "index out of range: " + at + " is not set; set the whole list (" + at + ": [...])");
        }
        cur[st.key] = YAML::Node(YAML::NodeType::Map);
      }
      next.reset(cur[st.key]);
    } else {
      const std::string here = index_path(at, st.index);
      if (!cur.IsSequence()) throw InputError(here, "is not a list (" + at + " is " + shape(cur) + ")");
      if (st.index >= cur.size()) {
        throw InputError(here, "index out of range: " + at + " has " + std::to_string(cur.size()) + " entries");
      }
      at = here;
      if (last) {
        check_replaced(cur[st.index], value, at);
        cur[st.index] = YAML::Clone(value);
        return;
      }
      next.reset(cur[st.index]);
    }
    cur.reset(next);
  }
}

/// controller.solver.settings rewritten for the solver named at controller.solver.name, from
/// the settings `solvers` holds for each solver (removed for an unknown name, which the
/// session's validation reports).
void select_solver(YAML::Node root, const SolverConfig& solvers) {
  YAML::Node solver = root["controller"]["solver"];
  if (!solver["name"].IsScalar()) return;
  SolverConfig config = solvers;
  config.name = solver["name"].Scalar();
  const std::vector<SettingInfo> settings = solver_settings(config);
  if (settings.empty()) {
    solver.remove("settings");
    return;
  }
  YAML::Node map(YAML::NodeType::Map);
  for (const SettingInfo& info : settings) map[info.name] = YAML::Load(format_setting(info));
  solver["settings"] = map;
}

/// `kept` with the name and settings of `selected`'s solver: the other solvers keep theirs.
SolverConfig with_settings_of(SolverConfig kept, const SolverConfig& selected) {
  kept.name = selected.name;
  for (const SettingInfo& info : solver_settings(selected)) set_solver_setting(kept, info.name, info.value);
  return kept;
}

}  // namespace

// -----------------------------------------------------------------------------------------
// [SECTION] SessionEditor
// -----------------------------------------------------------------------------------------

struct SessionEditor::Tree {
  YAML::Node root;
  std::string source;
  bool from_session = false;
  SolverConfig solvers;  ///< from a Session: the settings of every solver
  std::string source_dir;

  Tree() = default;
  Tree(const Tree& other)
      : root(YAML::Clone(other.root)),
        source(other.source),
        from_session(other.from_session),
        solvers(other.solvers),
        source_dir(other.source_dir) {}
};

SessionEditor::SessionEditor(const std::string& yaml_text, const std::string& source)
    : tree_(std::make_unique<Tree>()) {
  tree_->root = load_session_tree(yaml_text, source);
  tree_->source = source;
}

SessionEditor::SessionEditor(const Session& s) : tree_(std::make_unique<Tree>()) {
  tree_->root = YAML::Load(session_to_yaml(s));
  tree_->source = "session";
  tree_->from_session = true;
  tree_->solvers = s.controller.solver;
  tree_->source_dir = s.source_dir;
}

SessionEditor::SessionEditor(const SessionEditor& other) : tree_(std::make_unique<Tree>(*other.tree_)) {}

SessionEditor& SessionEditor::operator=(const SessionEditor& other) {
  if (this != &other) tree_ = std::make_unique<Tree>(*other.tree_);
  return *this;
}

SessionEditor::SessionEditor(SessionEditor&&) noexcept = default;
SessionEditor& SessionEditor::operator=(SessionEditor&&) noexcept = default;
SessionEditor::~SessionEditor() = default;

void SessionEditor::set(const std::string& path, const std::string& value) {
  const std::vector<KeyStep> steps = parse_key_path(path);
  const YAML::Node v = parse_value(value, path);
  YAML::Node& root = tree_->root;
  if (is_weight_entry(steps)) {
    weight_as_rows(root, steps[1].key);
    write_at(root, steps, v);
    if (steps[2].index != steps[3].index) {
      std::vector<KeyStep> mirror = steps;
      std::swap(mirror[2].index, mirror[3].index);
      write_at(root, mirror, v);
    }
  } else {
    write_at(root, steps, v);
  }
  if (tree_->from_session && path == "controller.solver.name") select_solver(root, tree_->solvers);
}

Session SessionEditor::session(const std::string& source) const {
  const std::string& name = source.empty() ? tree_->source : source;
  Session s;
  if (tree_->from_session) {
    try {
      s = read_session_tree(tree_->root, tree_->source_dir);
    } catch (const YAML::Exception& e) {
      throw InputError(name, std::string("cannot read the session: ") + e.what());
    }
    s.controller.solver = with_settings_of(tree_->solvers, s.controller.solver);
    s.source_dir = tree_->source_dir;
  } else {
    YAML::Emitter out;
    out << tree_->root;
    s = parse_session(out.c_str(), name, tree_->source_dir);
  }
  check_reference_parameters(s.reference);
  return s;
}

// -----------------------------------------------------------------------------------------
// [SECTION] Values of a Session
// -----------------------------------------------------------------------------------------

namespace {

/// The session's tree with every optional key written, so that defaults are listed too.
YAML::Node full_tree(const Session& s) { return YAML::Load(write_session(s, true)); }

void list_value(const YAML::Node& node, const std::string& path, std::vector<SessionKey>& out) {
  if (!present(node)) {
    out.push_back({path, ""});
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) list_value(node[i], index_path(path, i), out);
  } else {
    out.push_back({path, node_text(node)});
  }
}

void list_mapping(const YAML::Node& node, const std::string& path, const Session& s, std::vector<SessionKey>& out) {
  const std::vector<std::string> keys = mapping_keys(path, s).value_or(std::vector<std::string>{});
  for (const std::string& key : keys) {
    const std::string child = child_path(path, key);
    const YAML::Node value = present(node) && node.IsMap() ? node[key] : YAML::Node();
    if (mapping_keys(child, s)) {
      list_mapping(value, child, s, out);
    } else if (present(value) || path != "reference" || lists_unset_reference_key(key, s.reference)) {
      list_value(value, child, out);
    }
  }
}

}  // namespace

std::vector<SessionKey> session_keys(const Session& s) {
  std::vector<SessionKey> out;
  const YAML::Node root = full_tree(s);
  list_mapping(root, "", s, out);
  return out;
}

std::string get_session_value(const Session& s, const std::string& path) {
  const std::vector<KeyStep> steps = parse_key_path(path);
  YAML::Node root = full_tree(s);
  if (is_weight_entry(steps)) weight_as_rows(root, steps[1].key);
  YAML::Node cur;
  cur.reset(root);
  std::string at;
  for (const KeyStep& st : steps) {
    YAML::Node next;
    if (!is_index(st)) {
      const auto keys = mapping_keys(at, s);
      if (!keys && present(cur) && cur.IsSequence()) {
        throw InputError(at, "is a list; index it (" + at + "[0]) instead of ." + st.key);
      }
      if (!keys) throw InputError(at, "is a value (" + describe(cur) + "), it has no key '" + st.key + "'");
      at = child_path(at, st.key);
      if (std::find(keys->begin(), keys->end(), st.key) == keys->end()) {
        throw InputError(at, "unknown key; expected one of " + join(*keys));
      }
      if (present(cur) && cur.IsMap()) {
        const YAML::Node child = static_cast<const YAML::Node&>(cur)[st.key];
        if (child.IsDefined()) next.reset(child);
      }
    } else {
      const std::string here = index_path(at, st.index);
      if (!present(cur)) throw InputError(here, "index out of range: " + at + " is not set");
      if (!cur.IsSequence()) throw InputError(here, "is not a list (" + at + " is " + shape(cur) + ")");
      if (st.index >= cur.size()) {
        throw InputError(here, "index out of range: " + at + " has " + std::to_string(cur.size()) + " entries");
      }
      next.reset(static_cast<const YAML::Node&>(cur)[st.index]);
      at = here;
    }
    cur.reset(next);
  }
  if (const auto keys = mapping_keys(at, s)) {
    throw InputError(at, "is a mapping; get one of its keys (" + join(*keys) + ")");
  }
  return present(cur) ? node_text(cur) : std::string();
}

void set_session_value(Session& s, const std::string& path, const std::string& value) {
  SessionEditor editor(s);
  editor.set(path, value);
  s = editor.session();
}

}  // namespace mpc
