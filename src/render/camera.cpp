// meshbits: views, framing and primary rays (include/meshbits/render/render.hpp).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <string>

#include "meshbits/render/render.hpp"

namespace meshbits {
namespace {

using V3 = std::array<double, 3>;

V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
V3 normalized(const V3& a) {
  const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  return l > 0 ? V3{a[0] / l, a[1] / l, a[2] / l} : a;
}

// A finite double, the whole text (leading/trailing spaces allowed).
bool parse_double(std::string_view s, double& out) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size() && std::isfinite(out);
}

constexpr double kPi = std::numbers::pi;
constexpr double kHalfFovDeg = 15;  // 30 degree field of view on the shorter side
constexpr double kMargin = 1.05;

}  // namespace

double Box::diagonal() const {
  if (empty()) return 0;
  const V3 d = sub(max, min);
  return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

Result<View> parse_view(std::string_view text) {
  if (text == "iso") return View{};
  if (text == "front") return View{0, 0};
  if (text == "back") return View{180, 0};
  if (text == "side" || text == "right") return View{90, 0};
  if (text == "left") return View{-90, 0};
  if (text == "top") return View{0, 90};
  if (text == "bottom") return View{0, -90};
  const size_t comma = text.find(',');
  View v;
  if (comma != std::string_view::npos && parse_double(text.substr(0, comma), v.azimuth_deg) &&
      parse_double(text.substr(comma + 1), v.elevation_deg) && std::fabs(v.elevation_deg) <= 90 &&
      std::fabs(v.azimuth_deg) <= 1e6) {
    return v;
  }
  std::string m = "unknown view '";
  m.append(text.substr(0, 64))
      .append("': use iso, front, back, side, left, top, bottom or AZ,EL in degrees (|EL| <= 90)");
  return Error{Status::kInvalidArgument, m};
}

Camera frame_camera(const Box& box, const View& view, uint32_t width, uint32_t height,
                    Projection projection, double zoom, std::optional<V3> target) {
  V3 centre{0, 0, 0};
  double radius = 1;
  if (!box.empty()) {
    centre = {(box.min[0] + box.max[0]) / 2, (box.min[1] + box.max[1]) / 2,
              (box.min[2] + box.max[2]) / 2};
    radius = box.diagonal() / 2;
    if (!(radius > 0) || !std::isfinite(radius)) radius = 1;
  }
  const V3 look = target ? *target : centre;
  const double az = view.azimuth_deg * kPi / 180, el = view.elevation_deg * kPi / 180;
  const V3 towards_eye{std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
  Camera c;
  c.projection = projection;
  c.forward = normalized(V3{-towards_eye[0], -towards_eye[1], -towards_eye[2]});
  // Looking straight down (up): image up is the azimuth's "away" direction (-z for top at 0).
  const double s = el > 0 ? -1.0 : 1.0;
  const V3 up_hint =
      std::fabs(std::cos(el)) < 1e-9 ? V3{s * std::sin(az), 0, s * std::cos(az)} : V3{0, 1, 0};
  c.right = normalized(cross(c.forward, up_hint));
  c.up = cross(c.right, c.forward);
  if (!(zoom > 0) || !std::isfinite(zoom)) zoom = 1;
  const double aspect_short =
      width >= height ? 1.0 : static_cast<double>(height) / static_cast<double>(width);
  double distance;
  if (projection == Projection::kPerspective) {
    const double half = kHalfFovDeg * kPi / 180;
    distance = kMargin * radius / std::sin(half);
    c.half_height = std::tan(half) * aspect_short / zoom;
  } else {
    distance = 3 * radius;
    c.half_height = kMargin * radius * aspect_short / zoom;
  }
  // The eye is placed from the box centre (zoom and target keep it where zoom 1 puts it).
  const V3 from = target ? look : centre;
  c.eye = {from[0] + towards_eye[0] * distance, from[1] + towards_eye[1] * distance,
           from[2] + towards_eye[2] * distance};
  return c;
}

void camera_ray(const Camera& c, uint32_t width, uint32_t height, uint32_t x, uint32_t y,
                float origin[3], float direction[3]) {
  camera_ray_at(c, width, height, x + 0.5, y + 0.5, origin, direction);
}

void camera_ray_at(const Camera& c, uint32_t width, uint32_t height, double image_x, double image_y,
                   float origin[3], float direction[3]) {
  const double hh = c.half_height;
  const double hw = hh * static_cast<double>(width) / static_cast<double>(height);
  const double px = (image_x / width * 2 - 1) * hw;
  const double py = (1 - image_y / height * 2) * hh;
  if (c.projection == Projection::kPerspective) {
    V3 d{c.forward[0] + px * c.right[0] + py * c.up[0],
         c.forward[1] + px * c.right[1] + py * c.up[1],
         c.forward[2] + px * c.right[2] + py * c.up[2]};
    d = normalized(d);
    for (int i = 0; i < 3; ++i) {
      origin[i] = static_cast<float>(c.eye[i]);
      direction[i] = static_cast<float>(d[i]);
    }
  } else {
    for (int i = 0; i < 3; ++i) {
      origin[i] = static_cast<float>(c.eye[i] + px * c.right[i] + py * c.up[i]);
      direction[i] = static_cast<float>(c.forward[i]);
    }
  }
}

}  // namespace meshbits
