// Window backend: GLFW 3.3 with a legacy (compatibility) GL context and ImGui's GLFW
// platform and OpenGL2 renderer backends, the same renderer the offscreen backend uses.
#include "backend_glfw.hpp"

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl2.h>
#include <imgui.h>

#include <cfloat>
#include <string>

#include "backend.hpp"
#include "mpc/common/error.hpp"

namespace mpc::gui {

namespace {

std::string glfw_error() {
  const char* description = nullptr;
  glfwGetError(&description);
  return description != nullptr ? description : "unknown error";
}

class GlfwBackend final : public Backend {
 public:
  ~GlfwBackend() override { shutdown(); }

  void init(const BackendOptions& options) override {
    if (glfwInit() == GLFW_FALSE)
      throw InputError("GLFW", "glfwInit failed: " + glfw_error() + " (is a display available?)");
    glfw_ = true;
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 2);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 1);
    ignore_input_ = options.ignore_input;
    window_ = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
    if (window_ == nullptr) throw InputError("GLFW", "cannot create a window: " + glfw_error());
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(1);
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    create_imgui_context(fw, fh);
    imgui_ = true;
    if (!ImGui_ImplGlfw_InitForOpenGL(window_, true) || !ImGui_ImplOpenGL2_Init())
      throw InputError("GLFW", "ImGui backends failed to initialise");
    backends_ = true;
  }

  bool new_frame() override {
    glfwPollEvents();
    if (glfwWindowShouldClose(window_)) return false;
    ImGui_ImplOpenGL2_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    if (ignore_input_) {
      ImGuiIO& io = ImGui::GetIO();
      io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
      for (bool& down : io.MouseDown) down = false;
    }
    ImGui::NewFrame();
    return true;
  }

  void render() override {
    ImGui::Render();
    glfwGetFramebufferSize(window_, &fb_width_, &fb_height_);
    glViewport(0, 0, fb_width_, fb_height_);
    glClearColor(0.08f, 0.085f, 0.10f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL2_RenderDrawData(ImGui::GetDrawData());
  }

  void present() override { glfwSwapBuffers(window_); }

  void set_title(const std::string& title) override {
    if (window_ != nullptr) glfwSetWindowTitle(window_, title.c_str());
  }

  Image read_pixels() override {
    glReadBuffer(GL_BACK);
    return read_gl_framebuffer(fb_width_, fb_height_);
  }

  void shutdown() override {
    if (backends_) {
      ImGui_ImplOpenGL2_Shutdown();
      ImGui_ImplGlfw_Shutdown();
    }
    backends_ = false;
    if (imgui_) ImGui::DestroyContext();
    imgui_ = false;
    if (window_ != nullptr) glfwDestroyWindow(window_);
    window_ = nullptr;
    if (glfw_) glfwTerminate();
    glfw_ = false;
  }

 private:
  GLFWwindow* window_ = nullptr;
  int fb_width_ = 0, fb_height_ = 0;
  bool glfw_ = false, imgui_ = false, backends_ = false, ignore_input_ = false;
};

}  // namespace

std::unique_ptr<Backend> make_glfw_backend() { return std::make_unique<GlfwBackend>(); }

}  // namespace mpc::gui
