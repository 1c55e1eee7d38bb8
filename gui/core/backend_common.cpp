// Pieces every backend shares: the ImGui context with the studio's look, framebuffer
// read-back and PNG writing.
#include <GL/gl.h>
#include <imgui.h>
#include <stb_image_write.h>

#include <algorithm>
#include <filesystem>

#include "backend.hpp"
#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"

namespace mpc::gui {

namespace {

// Latin-1 (µ, ±, °), Greek (θ, φ, ρ), punctuation, arrows and maths operators (≤, ≥, ‖).
constexpr ImWchar kGlyphRanges[] = {0x0020, 0x00FF, 0x0370, 0x03FF, 0x2010, 0x2044, 0x2190, 0x21FF, 0x2200, 0x22FF, 0};

void apply_studio_style() {
  ImGui::StyleColorsDark();
  ImGuiStyle& s = ImGui::GetStyle();
  s.WindowRounding = 0.0f;
  s.ChildRounding = 0.0f;
  s.FrameRounding = 3.0f;
  s.GrabRounding = 3.0f;
  s.PopupRounding = 3.0f;
  s.ScrollbarRounding = 3.0f;
  s.TabRounding = 3.0f;
  s.WindowBorderSize = 1.0f;
  s.FrameBorderSize = 0.0f;
  s.WindowPadding = ImVec2(10, 8);
  s.FramePadding = ImVec2(6, 3);
  s.ItemSpacing = ImVec2(8, 5);
  s.ItemInnerSpacing = ImVec2(5, 4);
  s.IndentSpacing = 14.0f;
  s.ScrollbarSize = 12.0f;
  s.GrabMinSize = 9.0f;
  s.WindowTitleAlign = ImVec2(0.0f, 0.5f);

  ImVec4* c = s.Colors;
  const ImVec4 accent(0.30f, 0.62f, 0.94f, 1.00f);
  c[ImGuiCol_Text] = ImVec4(0.90f, 0.91f, 0.93f, 1.00f);
  c[ImGuiCol_TextDisabled] = ImVec4(0.52f, 0.55f, 0.60f, 1.00f);
  c[ImGuiCol_WindowBg] = ImVec4(0.115f, 0.125f, 0.145f, 1.00f);
  c[ImGuiCol_ChildBg] = ImVec4(0.0f, 0.0f, 0.0f, 0.0f);
  c[ImGuiCol_PopupBg] = ImVec4(0.13f, 0.14f, 0.16f, 0.98f);
  c[ImGuiCol_Border] = ImVec4(0.22f, 0.24f, 0.28f, 1.00f);
  c[ImGuiCol_FrameBg] = ImVec4(0.18f, 0.20f, 0.23f, 1.00f);
  c[ImGuiCol_FrameBgHovered] = ImVec4(0.23f, 0.26f, 0.30f, 1.00f);
  c[ImGuiCol_FrameBgActive] = ImVec4(0.26f, 0.30f, 0.36f, 1.00f);
  c[ImGuiCol_TitleBg] = ImVec4(0.085f, 0.09f, 0.105f, 1.00f);
  c[ImGuiCol_TitleBgActive] = ImVec4(0.10f, 0.11f, 0.13f, 1.00f);
  c[ImGuiCol_TitleBgCollapsed] = c[ImGuiCol_TitleBg];
  c[ImGuiCol_MenuBarBg] = ImVec4(0.09f, 0.095f, 0.11f, 1.00f);
  c[ImGuiCol_CheckMark] = accent;
  c[ImGuiCol_SliderGrab] = ImVec4(0.30f, 0.62f, 0.94f, 0.85f);
  c[ImGuiCol_SliderGrabActive] = accent;
  c[ImGuiCol_Button] = ImVec4(0.20f, 0.36f, 0.55f, 0.80f);
  c[ImGuiCol_ButtonHovered] = ImVec4(0.25f, 0.45f, 0.68f, 1.00f);
  c[ImGuiCol_ButtonActive] = ImVec4(0.28f, 0.52f, 0.80f, 1.00f);
  c[ImGuiCol_Header] = ImVec4(0.19f, 0.22f, 0.27f, 1.00f);
  c[ImGuiCol_HeaderHovered] = ImVec4(0.23f, 0.28f, 0.35f, 1.00f);
  c[ImGuiCol_HeaderActive] = ImVec4(0.26f, 0.33f, 0.42f, 1.00f);
  c[ImGuiCol_Separator] = c[ImGuiCol_Border];
  c[ImGuiCol_TableHeaderBg] = ImVec4(0.16f, 0.18f, 0.21f, 1.00f);
  c[ImGuiCol_TableBorderStrong] = c[ImGuiCol_Border];
  c[ImGuiCol_TableBorderLight] = ImVec4(0.19f, 0.21f, 0.24f, 1.00f);
  c[ImGuiCol_TableRowBgAlt] = ImVec4(1.0f, 1.0f, 1.0f, 0.025f);
}

void load_fonts() {
  ImGuiIO& io = ImGui::GetIO();
  const char* candidates[] = {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf",
                              "/usr/share/fonts/dejavu/DejaVuSans.ttf"};
  for (const char* path : candidates) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) continue;
    ImFontConfig cfg;
    cfg.OversampleH = 2;
    cfg.OversampleV = 1;
    if (io.Fonts->AddFontFromFileTTF(path, 15.0f, &cfg, kGlyphRanges) != nullptr) return;
  }
  io.Fonts->AddFontDefault();  // ProggyClean, built in
}

}  // namespace

void create_imgui_context(int width, int height) {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // the layout is computed every frame
  io.LogFilename = nullptr;
  io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
  apply_studio_style();
  load_fonts();
}

Image read_gl_framebuffer(int width, int height) {
  Image img;
  img.width = width;
  img.height = height;
  const std::size_t row = static_cast<std::size_t>(width) * 4;
  std::vector<unsigned char> bottom_up(row * static_cast<std::size_t>(height));
  glFinish();
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, bottom_up.data());
  img.rgba.resize(bottom_up.size());
  for (int y = 0; y < height; ++y)  // GL's origin is bottom-left
    std::copy_n(bottom_up.data() + row * static_cast<std::size_t>(height - 1 - y), row,
                img.rgba.data() + row * static_cast<std::size_t>(y));
  return img;
}

void write_png(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 4)
    throw InputError(path, "no image to write");
  // Encoded in memory, then written with write_file_atomic: a failed write leaves no partial
  // PNG (and an old file at the path as it was).
  std::string png;
  const auto append = [](void* out, void* data, int size) {
    static_cast<std::string*>(out)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
  };
  if (stbi_write_png_to_func(append, &png, image.width, image.height, 4, image.rgba.data(), image.width * 4) == 0)
    throw InputError(path, "cannot encode the image as PNG");
  write_file_atomic(path, png);
}

}  // namespace mpc::gui
