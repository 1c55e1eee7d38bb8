#pragma once
// The platform behind one interface: a GLFW window (gui/app/backend_glfw.cpp) or an OSMesa
// offscreen buffer (backend_osmesa.cpp). Both render with ImGui's OpenGL2 backend, so the
// window and the PNG renders draw exactly the same panels.
#include <memory>
#include <string>
#include <vector>

namespace mpc::gui {

struct BackendOptions {
  int width = 1600;   ///< [px]
  int height = 1000;  ///< [px]
  std::string title = "MPC Studio";
  bool ignore_input = false;  ///< no mouse or keyboard (deterministic screenshots)
};

/// RGBA pixels, top row first.
struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgba;  ///< width * height * 4
};

/// Frame loop: init(); while (new_frame()) { draw; render(); present(); } shutdown().
/// init() creates the ImGui context (with the studio's style and fonts); shutdown() destroys it.
class Backend {
 public:
  virtual ~Backend() = default;
  /// Throws mpc::InputError naming the backend ("OSMesa", "GLFW") on failure.
  virtual void init(const BackendOptions& options) = 0;
  /// Starts an ImGui frame. Returns false when the window was asked to close.
  virtual bool new_frame() = 0;
  /// Ends the ImGui frame and draws it into the back buffer.
  virtual void render() = 0;
  /// Shows the back buffer (a no-op offscreen).
  virtual void present() = 0;
  /// The rendered frame (call after render(), before present()).
  virtual Image read_pixels() = 0;
  /// Changes the window title (a no-op offscreen).
  virtual void set_title(const std::string& title) { (void)title; }
  virtual void shutdown() = 0;
};

std::unique_ptr<Backend> make_osmesa_backend();

/// Creates the ImGui context, applies the studio style and loads its font. Used by every
/// backend's init().
void create_imgui_context(int width, int height);
/// Reads the bound framebuffer (glReadPixels, bottom row first) into a top-row-first image.
Image read_gl_framebuffer(int width, int height);
/// Writes `image` as PNG, atomically (mpc::write_file_atomic). Throws mpc::InputError(path,
/// reason) on failure; no partial file is left.
void write_png(const Image& image, const std::string& path);

}  // namespace mpc::gui
