// Model matrices from files: Matrix Market and CSV through the common parsers, .mat files
// through matio (see mpc/model/matrix_file.hpp).
#include "mpc/model/matrix_file.hpp"

#include <matio.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <mutex>
#include <vector>

#include "mpc/common/csv.hpp"
#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/matrix_market.hpp"
#include "mpc/common/version.hpp"

namespace mpc {
namespace {

namespace fs = std::filesystem;

std::string extension_of(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// ---------------------------------------------------------------------------------------------
// matio: its diagnostics are kept (per thread) for our messages; its default handler prints to
// stderr and aborts on errors.

thread_local std::string matio_message;

void capture_matio_message(int /*level*/, char* message) {
  if (message) matio_message = message;
}

/// Installs the capturing handler once per process, then forgets the last message.
void begin_matio_call() {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("mpcstudio", &capture_matio_message); });
  matio_message.clear();
}

/// " (matio: <message>)" if matio said something since begin_matio_call, else "".
std::string matio_detail() { return matio_message.empty() ? "" : " (matio: " + matio_message + ")"; }

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

/// MATLAB's class names and bytes per element (0: not numeric), by matio_classes value
/// (MAT_C_EMPTY = 0 .. MAT_C_OPAQUE = 17).
constexpr const char* kClassNames[] = {"empty",  "cell",   "struct", "object", "char",     "sparse",
                                       "double", "single", "int8",   "uint8",  "int16",    "uint16",
                                       "int32",  "uint32", "int64",  "uint64", "function", "opaque"};
constexpr int kClassSizes[] = {0, 0, 0, 0, 0, 0, 8, 4, 1, 1, 2, 2, 4, 4, 8, 8, 0, 0};

const char* class_name(matio_classes c) {
  const auto i = static_cast<std::size_t>(c);
  return i < std::size(kClassNames) ? kClassNames[i] : "unknown";
}

/// Bytes per element of a numeric class (0 for the others).
int numeric_size(matio_classes c) {
  const auto i = static_cast<std::size_t>(c);
  return i < std::size(kClassSizes) ? kClassSizes[i] : 0;
}

template <class T>
void convert(const void* data, Eigen::MatrixXd& out) {
  const T* p = static_cast<const T*>(data);
  for (Eigen::Index k = 0; k < out.size(); ++k) out.data()[k] = static_cast<double>(p[k]);
}

/// The variable's data (column-major, its class's type) as doubles.
void to_double(const matvar_t& v, Eigen::MatrixXd& out) {
  switch (v.class_type) {
    case MAT_C_DOUBLE:
      return convert<double>(v.data, out);
    case MAT_C_SINGLE:
      return convert<float>(v.data, out);
    case MAT_C_INT8:
      return convert<std::int8_t>(v.data, out);
    case MAT_C_UINT8:
      return convert<std::uint8_t>(v.data, out);
    case MAT_C_INT16:
      return convert<std::int16_t>(v.data, out);
    case MAT_C_UINT16:
      return convert<std::uint16_t>(v.data, out);
    case MAT_C_INT32:
      return convert<std::int32_t>(v.data, out);
    case MAT_C_UINT32:
      return convert<std::uint32_t>(v.data, out);
    case MAT_C_INT64:
      return convert<std::int64_t>(v.data, out);
    case MAT_C_UINT64:
      return convert<std::uint64_t>(v.data, out);
    default:
      return;
  }
}

std::string dims_text(const matvar_t& v) {
  std::string s;
  for (int k = 0; k < v.rank; ++k) {
    if (k) s += 'x';
    s += std::to_string(v.dims[k]);
  }
  return s;
}

/// Why a variable is not a numeric matrix ("" if it is one).
std::string skip_reason(const matvar_t& v) {
  const std::string size = dims_text(v);
  if (v.rank != 2) return std::to_string(v.rank) + "-D " + class_name(v.class_type) + " " + size;
  if (v.isLogical) return "logical " + size;
  if (numeric_size(v.class_type) == 0) return std::string(class_name(v.class_type)) + " " + size;
  if (v.isComplex) return std::string("complex ") + class_name(v.class_type) + " " + size;
  if (static_cast<double>(v.dims[0]) * static_cast<double>(v.dims[1]) > static_cast<double>(kMaxMatrixFileEntries))
    return std::string(class_name(v.class_type)) + " " + size + ", too large";
  return "";
}

/// The file's first bytes say what it is when matio cannot open it.
std::string not_a_mat_file(const std::string& path) {
  char head[8] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(head, sizeof head);
  if (in.gcount() == 8 && std::memcmp(head, "\x89HDF\r\n\x1a\n", 8) == 0)
    return path +
           ": an HDF5 file but not a MATLAB v7.3 .mat file (Octave's 'save -hdf5' layout?); save with -v7 "
           "(or -v6)";
  return path + ": not a MATLAB/Octave .mat file (v4, v5, v7 or v7.3)" + matio_detail();
}

bool valid_variable_name(const std::string& name) {
  if (name.empty() || name.size() > 63 || !std::isalpha(static_cast<unsigned char>(name[0]))) return false;
  return std::all_of(name.begin(), name.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

std::string join_names(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

Eigen::MatrixXd read_matrix_file(const std::string& path, const std::string& where) {
  const std::string ext = extension_of(path);
  try {
    if (ext == ".mtx") {
      MatrixMarketOptions options;
      options.max_dense_entries = kMaxMatrixFileEntries;
      return matrix_market_dense(load_matrix_market(path, options), path);
    }
    if (ext == ".csv") return parse_matrix_csv(read_file(path), path);
  } catch (const InputError& e) {
    throw InputError(where, e.what());
  }
  throw InputError(where, path + ": unknown kind of matrix file '" + ext +
                              "' (expected .mtx for Matrix Market or .csv; a .mat file holds several variables)");
}

const Eigen::MatrixXd& MatFileContents::get(const std::string& name, const std::string& path,
                                            const std::string& where) const {
  const auto it = matrices.find(name);
  if (it != matrices.end()) return it->second;
  std::vector<std::string> have, other;
  for (const auto& [n, m] : matrices) have.push_back(n);
  for (const auto& [n, why] : skipped) other.push_back(n + " (" + why + ")");
  std::string msg = path + " has no numeric matrix '" + name + "'";
  const auto s = skipped.find(name);
  if (s != skipped.end()) msg += ": '" + name + "' is " + s->second;
  msg += have.empty() ? " (it has no numeric matrix" : " (it has " + join_names(have);
  if (!other.empty()) msg += "; skipped: " + join_names(other);
  throw InputError(where, msg + ")");
}

MatFileContents load_mat_file(const std::string& path, const std::string& where) {
  {
    errno = 0;
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw InputError(where, path + ": cannot open: " + (errno ? std::strerror(errno) : "unreadable"));
    // matio takes an empty file for a v4 file without variables.
    if (probe.peek() == std::ifstream::traits_type::eof())
      throw InputError(where, path + ": empty file, not a MATLAB/Octave .mat file");
  }
  begin_matio_call();
  MatPtr mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) throw InputError(where, not_a_mat_file(path));
  MatFileContents out;
  for (;;) {
    begin_matio_call();
    VarPtr info(Mat_VarReadNextInfo(mat.get()));
    if (!info) {
      if (!matio_message.empty()) throw InputError(where, path + ": cannot read the variables" + matio_detail());
      break;
    }
    const std::string name = info->name ? info->name : "";
    const std::string why = skip_reason(*info);
    if (!why.empty()) {
      out.skipped[name] = why;
      continue;
    }
    begin_matio_call();
    VarPtr var(Mat_VarRead(mat.get(), name.c_str()));
    const auto rows = static_cast<Eigen::Index>(info->dims[0]), cols = static_cast<Eigen::Index>(info->dims[1]);
    Eigen::MatrixXd M(rows, cols);
    if (M.size() > 0) {
      if (!var || !var->data || var->class_type != info->class_type || var->data_size != numeric_size(var->class_type))
        throw InputError(where, path + ": cannot read variable '" + name + "'" + matio_detail());
      to_double(*var, M);
    }
    out.matrices[name] = std::move(M);
  }
  return out;
}

std::map<std::string, Eigen::MatrixXd> read_mat_file(const std::string& path, const std::string& where) {
  return load_mat_file(path, where).matrices;
}

void write_mat_file(const std::string& path, const std::map<std::string, Eigen::MatrixXd>& vars,
                    MatFileVersion version) {
  for (const auto& [name, M] : vars)
    if (!valid_variable_name(name))
      throw InputError(
          path, "'" + name + "' is not a MATLAB variable name (a letter, then letters, digits or '_', at most 63)");
  // matio writes to a named file: build the file in a temporary one, then write its bytes
  // atomically to `path`.
  std::string scratch = (fs::temp_directory_path() / "mpcstudio_mat_XXXXXX.mat").string();
  const int fd = ::mkstemps(scratch.data(), 4);
  if (fd < 0) throw InputError(path, std::string("cannot write (temporary file): ") + std::strerror(errno));
  ::close(fd);
  struct Remove {
    const std::string& p;
    ~Remove() {
      std::error_code ec;
      fs::remove(p, ec);
    }
  } remove_scratch{scratch};
  {
    begin_matio_call();
    const std::string header = std::string("MATLAB 5.0 MAT-file, written by MPC Studio ") + kVersion;
    MatPtr mat(
        Mat_CreateVer(scratch.c_str(), header.c_str(), version == MatFileVersion::v73 ? MAT_FT_MAT73 : MAT_FT_MAT5));
    if (!mat) throw InputError(path, "cannot write (matio cannot create the file)" + matio_detail());
    for (const auto& [name, M] : vars) {
      Eigen::MatrixXd data = M;  // matio takes a non-const pointer
      size_t dims[2] = {static_cast<size_t>(M.rows()), static_cast<size_t>(M.cols())};
      begin_matio_call();
      VarPtr var(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), MAT_F_DONT_COPY_DATA));
      if (!var || Mat_VarWrite(mat.get(), var.get(), MAT_COMPRESSION_NONE) != 0)
        throw InputError(path, "cannot write variable '" + name + "'" + matio_detail());
    }
    begin_matio_call();
    if (Mat_Close(mat.release()) != 0) throw InputError(path, "cannot write (closing the file)" + matio_detail());
  }
  write_file_atomic(path, read_file(scratch));
}

}  // namespace mpc
