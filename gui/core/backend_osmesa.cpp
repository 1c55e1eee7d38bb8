// Offscreen backend: an OSMesa (llvmpipe) GL compatibility context rendering into a buffer
// we own, with ImGui's OpenGL2 renderer. There is no platform backend, so the display size,
// frame time and (absent) mouse are set by hand.
#include <GL/osmesa.h>
#include <backends/imgui_impl_opengl2.h>
#include <imgui.h>

#include <cfloat>

#include "backend.hpp"
#include "mpc/common/error.hpp"

namespace mpc::gui {

namespace {

class OsmesaBackend final : public Backend {
 public:
  ~OsmesaBackend() override { shutdown(); }

  void init(const BackendOptions& options) override {
    if (options.width <= 0 || options.height <= 0 || options.width > 16384 || options.height > 16384)
      throw InputError("OSMesa",
                       "bad image size " + std::to_string(options.width) + "x" + std::to_string(options.height));
    width_ = options.width;
    height_ = options.height;
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
    ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (ctx_ == nullptr) throw InputError("OSMesa", "OSMesaCreateContextAttribs failed");
    buffer_.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 4, 0);
    if (!OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_)) {
      OSMesaDestroyContext(ctx_);
      ctx_ = nullptr;
      throw InputError("OSMesa", "OSMesaMakeCurrent failed");
    }
    create_imgui_context(width_, height_);
    imgui_ = true;
    if (!ImGui_ImplOpenGL2_Init()) throw InputError("OSMesa", "ImGui OpenGL2 renderer failed to initialise");
    renderer_ = true;
  }

  bool new_frame() override {
    ImGui_ImplOpenGL2_NewFrame();
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(static_cast<float>(width_), static_cast<float>(height_));
    io.DisplayFramebufferScale = ImVec2(1.0f, 1.0f);
    io.DeltaTime = 1.0f / 60.0f;
    io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
    ImGui::NewFrame();
    return true;
  }

  void render() override {
    ImGui::Render();
    glViewport(0, 0, width_, height_);
    glClearColor(0.08f, 0.085f, 0.10f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    ImGui_ImplOpenGL2_RenderDrawData(ImGui::GetDrawData());
  }

  void present() override { glFlush(); }

  Image read_pixels() override { return read_gl_framebuffer(width_, height_); }

  void shutdown() override {
    if (renderer_) ImGui_ImplOpenGL2_Shutdown();
    renderer_ = false;
    if (imgui_) ImGui::DestroyContext();
    imgui_ = false;
    if (ctx_ != nullptr) OSMesaDestroyContext(ctx_);
    ctx_ = nullptr;
  }

 private:
  OSMesaContext ctx_ = nullptr;
  std::vector<unsigned char> buffer_;
  int width_ = 0, height_ = 0;
  bool imgui_ = false, renderer_ = false;
};

}  // namespace

std::unique_ptr<Backend> make_osmesa_backend() { return std::make_unique<OsmesaBackend>(); }

}  // namespace mpc::gui
