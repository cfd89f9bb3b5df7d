// Demo avatar: sample body primitives (round cones and ellipsoids tied to joints), drop samples
// buried inside other primitives, then build components, nodes, skinning, MLPs and blendshapes.
#include "splatcast/core/demo_avatar.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "splatcast/core/eigen.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/pruning.h"
#include "splatcast/core/random.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/core/spatial_grid.h"

namespace splatcast::core {
namespace {

enum class Material : uint8_t { kSkin, kHair, kShirt, kTrousers, kShoe };
enum class Shape : uint8_t { kRoundCone, kEllipsoid };

struct Primitive {
  Shape shape;
  Material material;
  Vec3d a, b;        // round cone: axis end points; ellipsoid: centre (a) and radii (b)
  double ra, rb;     // round cone radii at a and b
  int main_joint;    // skinning: the joint the primitive rides on
  int low_joint;     // blended in near t = 0 (-1: none)
  int high_joint;    // blended in near t = 1 (-1: none)
  Vec3d t0, t1;      // the axis along which t runs from 0 to 1
  bool occludes = true;
  double sleeve = 2.0;  // round cones: shirt up to this t, skin after
};

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

double param_t(const Primitive& p, const Vec3d& x) {
  const Vec3d axis = p.t1 - p.t0;
  return (x - p.t0).dot(axis) / axis.squaredNorm();
}

// Signed distance (approximate for ellipsoids and round cones, exact enough for burial tests).
double sdf(const Primitive& p, const Vec3d& x) {
  if (p.shape == Shape::kEllipsoid) {
    const Vec3d q = (x - p.a).cwiseQuotient(p.b);
    return (q.norm() - 1.0) * p.b.minCoeff();
  }
  const Vec3d ab = p.b - p.a;
  const double t = std::clamp((x - p.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (x - (p.a + t * ab)).norm() - (p.ra + t * (p.rb - p.ra));
}

Vec3d random_unit(Rng& rng) {
  const double z = rng.uniform(-1, 1), phi = rng.uniform(0, 6.283185307179586);
  const double r = std::sqrt(std::max(0.0, 1 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

double area_estimate(const Primitive& p) {
  if (p.shape == Shape::kEllipsoid) {
    const double a = p.b.x(), b = p.b.y(), c = p.b.z(), k = 1.6075;
    return 4 * 3.14159265 * std::pow((std::pow(a * b, k) + std::pow(a * c, k) + std::pow(b * c, k)) / 3, 1 / k);
  }
  const double len = (p.b - p.a).norm();
  return 3.14159265 * (p.ra + p.rb) * len + 2 * 3.14159265 * (p.ra * p.ra + p.rb * p.rb);
}

// A point on the surface and its outward normal.
void sample_surface(const Primitive& p, Rng& rng, Vec3d& x, Vec3d& n) {
  if (p.shape == Shape::kEllipsoid) {
    const Vec3d u = random_unit(rng);
    x = p.a + u.cwiseProduct(p.b);
    n = u.cwiseQuotient(p.b).normalized();
    return;
  }
  const Vec3d ab = p.b - p.a;
  const double len = ab.norm();
  const double lateral = 3.14159265 * (p.ra + p.rb) * len;
  const double caps = 2 * 3.14159265 * (p.ra * p.ra + p.rb * p.rb);
  if (rng.uniform() * (lateral + caps) < lateral) {
    const Vec3d axis = ab / len;
    const Vec3d side = (std::fabs(axis.y()) < 0.9 ? Vec3d::UnitY() : Vec3d::UnitX()).cross(axis).normalized();
    const Vec3d side2 = axis.cross(side);
    const double t = rng.uniform(), phi = rng.uniform(0, 6.283185307179586);
    n = std::cos(phi) * side + std::sin(phi) * side2;
    x = p.a + t * ab + (p.ra + t * (p.rb - p.ra)) * n;
  } else {
    const bool at_a = rng.uniform() * (p.ra * p.ra + p.rb * p.rb) < p.ra * p.ra;
    n = random_unit(rng);
    x = (at_a ? p.a : p.b) + (at_a ? p.ra : p.rb) * n;
  }
}

Vec3d joint(const std::vector<float>& j, int i) {
  return {j[static_cast<size_t>(3 * i)], j[static_cast<size_t>(3 * i + 1)], j[static_cast<size_t>(3 * i + 2)]};
}

std::vector<Primitive> body_primitives(const std::vector<float>& jr) {
  std::vector<Primitive> prims;
  auto cone = [&](Material m, Vec3d a, Vec3d b, double ra, double rb, int main, int low, int high, double sleeve = 2.0) {
    prims.push_back({Shape::kRoundCone, m, a, b, ra, rb, main, low, high, a, b, true, sleeve});
  };
  auto ellipsoid = [&](Material m, Vec3d c, Vec3d r, int main, int low, int high, Vec3d t0, Vec3d t1, bool occludes = true) {
    prims.push_back({Shape::kEllipsoid, m, c, r, 0, 0, main, low, high, t0, t1, occludes, 2.0});
  };
  const Vec3d up(0, 1, 0);
  ellipsoid(Material::kTrousers, {0, 0.93, -0.005}, {0.165, 0.12, 0.115}, 0, -1, 3, {0, 0.83, 0}, {0, 1.03, 0});
  ellipsoid(Material::kShirt, {0, 1.10, -0.01}, {0.15, 0.14, 0.105}, 3, 0, 6, {0, 0.97, 0}, {0, 1.22, 0});
  ellipsoid(Material::kShirt, {0, 1.30, -0.005}, {0.172, 0.16, 0.115}, 9, 6, 12, {0, 1.16, 0}, {0, 1.44, 0});
  cone(Material::kSkin, {0, 1.40, -0.015}, {0, 1.53, 0.0}, 0.056, 0.05, 12, 9, 15);
  ellipsoid(Material::kSkin, {0, 1.62, 0.012}, {0.088, 0.113, 0.103}, 15, 12, -1, {0, 1.52, 0}, {0, 1.72, 0});
  ellipsoid(Material::kHair, {0, 1.643, -0.004}, {0.096, 0.118, 0.11}, 15, -1, -1, {0, 1.52, 0}, {0, 1.72, 0}, false);
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    const int collar = 13 + side, shoulder = 16 + side, elbow = 18 + side, wrist = 20 + side;
    const int hip = 1 + side, knee = 4 + side, ankle = 7 + side, foot = 10 + side;
    cone(Material::kShirt, Vec3d(0.04 * s, 1.385, -0.01), joint(jr, shoulder), 0.062, 0.06, collar, 9, shoulder);
    cone(Material::kShirt, joint(jr, shoulder), joint(jr, elbow), 0.056, 0.044, shoulder, collar, elbow);
    cone(Material::kShirt, joint(jr, elbow), joint(jr, wrist), 0.043, 0.032, elbow, shoulder, wrist, 0.55);
    const Vec3d hand = joint(jr, wrist) + Vec3d(0.075 * s, -0.005, 0.0);
    ellipsoid(Material::kSkin, hand, {0.07, 0.024, 0.043}, wrist, elbow, -1, joint(jr, wrist) - Vec3d(0.03 * s, 0, 0),
              joint(jr, wrist) + Vec3d(0.15 * s, 0, 0));
    cone(Material::kTrousers, joint(jr, hip) + Vec3d(0.005 * s, 0.02, 0), joint(jr, knee), 0.088, 0.056, hip, 0, knee);
    cone(Material::kTrousers, joint(jr, knee), joint(jr, ankle) + Vec3d(0, 0.02, 0), 0.054, 0.04, knee, hip, ankle);
    const Vec3d heel = joint(jr, ankle), toe = joint(jr, foot);
    ellipsoid(Material::kShoe, Vec3d(heel.x(), 0.048, 0.5 * (heel.z() + toe.z()) + 0.01), {0.05, 0.048, 0.125}, ankle, knee,
              foot, Vec3d(heel.x(), 0.05, heel.z() - 0.05), Vec3d(toe.x(), 0.05, toe.z() + 0.05));
  }
  (void)up;
  return prims;
}

// Surface colour of a sample (linear RGB) with procedural detail.
Vec3d material_color(const Primitive& p, const Vec3d& x, Rng& rng, const std::vector<float>& jr) {
  const double noise = rng.uniform(-1, 1);
  Material m = p.material;
  if (p.shape == Shape::kRoundCone && param_t(p, x) > p.sleeve) m = Material::kSkin;
  switch (m) {
    case Material::kSkin: {
      Vec3d c(0.80, 0.58, 0.47);
      for (int eye : {23, 24}) {
        if ((x - joint(jr, eye)).norm() < 0.014) return {0.06, 0.05, 0.05};
      }
      const Vec3d mouth(0, 1.573, 0.108);
      if ((x - mouth).cwiseProduct(Vec3d(1, 3, 2)).norm() < 0.03) c = {0.62, 0.28, 0.27};
      return c * (1 + 0.04 * noise);
    }
    case Material::kHair: return Vec3d(0.13, 0.085, 0.055) * (1 + 0.25 * std::sin(x.x() * 900 + x.y() * 40));
    case Material::kShirt: {
      const bool stripe = std::fmod(std::fabs(x.y() * 25.0), 1.0) < 0.22;
      return (stripe ? Vec3d(0.92, 0.90, 0.85) : Vec3d(0.10, 0.42, 0.62)) * (1 + 0.03 * noise);
    }
    case Material::kTrousers: return Vec3d(0.12, 0.16, 0.30) * (1 + 0.12 * noise);
    case Material::kShoe: return x.y() < 0.012 ? Vec3d(0.9, 0.9, 0.88) : Vec3d(0.07, 0.06, 0.06) * (1 + 0.2 * noise);
  }
  return {0.5, 0.5, 0.5};
}

Eigen::Quaterniond frame_rotation(const Vec3d& n) {
  const Vec3d t1 = (std::fabs(n.y()) < 0.9 ? Vec3d::UnitY() : Vec3d::UnitX()).cross(n).normalized();
  const Vec3d t2 = n.cross(t1);
  Mat3d r;
  r.col(0) = t1;
  r.col(1) = t2;
  r.col(2) = n;
  return Eigen::Quaterniond(r).normalized();
}

struct Sample {
  Vec3d x, n, color;
  int prim;
};

template <typename T>
void permute(std::vector<T>& v, const std::vector<uint32_t>& order, size_t width) {
  std::vector<T> out(v.size());
  for (size_t i = 0; i < order.size(); ++i) std::copy_n(&v[order[i] * width], width, &out[i * width]);
  v = std::move(out);
}

}  // namespace

Result<ModelData> make_demo_avatar(const DemoAvatarOptions& o, const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  if (o.num_gaussians < 64 || o.num_gaussians > (1u << 24)) return make_error("demo: num_gaussians {} outside [64, 2^24]", o.num_gaussians);
  if (o.num_components < 1 || o.num_components > o.num_gaussians / 4 || o.num_components > 65535) {
    return make_error("demo: num_components {} must be in [1, min(N/4, 65535)]", o.num_components);
  }
  if (o.num_nodes < 3 || o.num_nodes > o.num_gaussians) return make_error("demo: num_nodes {} must be in [3, N]", o.num_nodes);

  const uint32_t N = o.num_gaussians, G = o.num_components, Ns = o.num_nodes, B = 16, H = 32;
  const std::vector<float> jr = standard_rest_joints();
  const std::vector<Primitive> prims = body_primitives(jr);
  Rng rng(o.seed);

  // 1. Surface samples, area-proportional, rejecting those buried in another primitive.
  std::vector<double> cdf;
  double total_area = 0;
  for (const auto& p : prims) cdf.push_back(total_area += area_estimate(p));
  std::vector<Sample> samples;
  samples.reserve(N);
  while (samples.size() < N) {
    const double pick = rng.uniform() * total_area;
    const int pi = static_cast<int>(std::lower_bound(cdf.begin(), cdf.end(), pick) - cdf.begin());
    const Primitive& p = prims[static_cast<size_t>(pi)];
    Vec3d x, n;
    sample_surface(p, rng, x, n);
    if (p.material == Material::kHair && !(x.y() > 1.652 || (x.z() < -0.02 && x.y() > 1.57))) continue;
    bool buried = false;
    for (size_t q = 0; q < prims.size() && !buried; ++q) {
      if (static_cast<int>(q) != pi && prims[q].occludes && sdf(prims[q], x) < -0.003) buried = true;
    }
    if (p.shape == Shape::kRoundCone && sdf(p, x) < -1e-6) buried = true;  // cap points inside the cone
    if (buried) continue;
    samples.push_back({x, n, material_color(p, x, rng, jr), pi});
  }
  say(fmt::format("sampled {} Gaussians on {} body primitives ({:.2f} m² estimated)", N, prims.size(), total_area));

  ModelData d;
  d.name = "splatcast-demo";
  d.num_components = G;
  d.feature_size = B;
  d.hidden_size = H;
  d.num_nodes = Ns;
  d.parents.assign(kSmplxParents.begin(), kSmplxParents.end());
  d.joint_rest = jr;
  d.generator = "splatcast make-demo";
  d.training_set = "procedural";
  d.seed = o.seed;
  d.notes = "Procedural clothed humanoid; hand-set MLPs and blendshapes (fold darkening, cloth bulge, mouth).";
  d.default_camera = Camera::orbit({0, 0.9, 0}, 0, 5, 3.2, 512, 512, 40);

  std::vector<float> pos(size_t{N} * 3);
  for (size_t k = 0; k < N; ++k) {
    for (int a = 0; a < 3; ++a) pos[3 * k + static_cast<size_t>(a)] = static_cast<float>(samples[k].x[a]);
  }

  // 2. Components: Poisson-disk samples of the Gaussians, each Gaussian to the nearest one.
  const auto centres_idx = poisson_disk_sample(pos, G, o.seed ^ 0x5eedull);
  std::vector<float> centres;
  for (uint32_t c : centres_idx) centres.insert(centres.end(), &pos[3 * size_t{c}], &pos[3 * size_t{c}] + 3);
  std::vector<uint16_t> component(N);
  {
    PointGrid grid(centres, 0.08f);
    for (size_t k = 0; k < N; ++k) {
      uint32_t idx;
      float d2;
      grid.nearest(&pos[3 * k], 1, &idx, &d2);
      component[k] = static_cast<uint16_t>(idx);
    }
  }
  std::vector<uint32_t> order(N);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return component[a] < component[b]; });
  {
    std::vector<Sample> sorted(N);
    for (size_t i = 0; i < N; ++i) sorted[i] = samples[order[i]];
    samples = std::move(sorted);
    permute(component, order, 1);
    permute(pos, order, 3);
  }
  say(fmt::format("{} components by Poisson-disk sampling", G));

  // 3. Per-Gaussian canonical attributes and skinning.
  const float spacing = static_cast<float>(std::sqrt(total_area * 0.8 / N));
  d.position = pos;
  d.component = component;
  d.rotation.resize(size_t{N} * 4);
  d.log_scale.resize(size_t{N} * 3);
  d.color.resize(size_t{N} * 3);
  d.opacity.resize(N);
  d.skin_joint.resize(size_t{N} * 4);
  d.skin_weight.resize(size_t{N} * 4);
  for (size_t k = 0; k < N; ++k) {
    const Sample& s = samples[k];
    const Primitive& p = prims[static_cast<size_t>(s.prim)];
    const auto q = frame_rotation(s.n);
    d.rotation[4 * k] = static_cast<float>(q.w());
    d.rotation[4 * k + 1] = static_cast<float>(q.x());
    d.rotation[4 * k + 2] = static_cast<float>(q.y());
    d.rotation[4 * k + 3] = static_cast<float>(q.z());
    const float jitter = static_cast<float>(rng.uniform(0.85, 1.15));
    d.log_scale[3 * k] = std::log(0.75f * spacing * jitter);
    d.log_scale[3 * k + 1] = std::log(0.75f * spacing / jitter);
    d.log_scale[3 * k + 2] = std::log(0.18f * spacing);
    for (int a = 0; a < 3; ++a) d.color[3 * k + static_cast<size_t>(a)] = static_cast<float>(s.color[a]);
    d.opacity[k] = 0.95f;
    const double t = param_t(p, s.x);
    float w[3] = {1.0f, p.low_joint >= 0 ? 0.5f * static_cast<float>(smoothstep(0.3, 0.0, t)) : 0.0f,
                  p.high_joint >= 0 ? 0.5f * static_cast<float>(smoothstep(0.7, 1.0, t)) : 0.0f};
    const int joints[3] = {p.main_joint, std::max(p.low_joint, 0), std::max(p.high_joint, 0)};
    const float sum = w[0] + w[1] + w[2];
    for (int m = 0; m < 3; ++m) {
      d.skin_joint[4 * k + static_cast<size_t>(m)] = static_cast<uint8_t>(joints[m]);
      d.skin_weight[4 * k + static_cast<size_t>(m)] = w[m] / sum;
    }
    d.skin_joint[4 * k + 3] = static_cast<uint8_t>(p.main_joint);
    d.skin_weight[4 * k + 3] = 0.0f;
  }

  // 4. Control nodes sampled from the Gaussians; 3-NN inverse-distance weights.
  const auto node_src = poisson_disk_sample(pos, Ns, o.seed ^ 0x0de5ull);
  std::vector<float> node_pos;
  d.node_component.resize(Ns);
  for (size_t n = 0; n < Ns; ++n) {
    node_pos.insert(node_pos.end(), &pos[3 * size_t{node_src[n]}], &pos[3 * size_t{node_src[n]}] + 3);
    d.node_component[n] = component[node_src[n]];
  }
  d.node_index.resize(size_t{N} * 3);
  d.node_weight.resize(size_t{N} * 3);
  {
    PointGrid grid(node_pos, 0.03f);
    for (size_t k = 0; k < N; ++k) {
      uint32_t idx[3];
      float d2[3];
      grid.nearest(&pos[3 * k], 3, idx, d2);
      float w[3], sum = 0;
      for (int j = 0; j < 3; ++j) sum += w[j] = 1.0f / (std::sqrt(d2[j]) + 1e-4f);
      for (int j = 0; j < 3; ++j) {
        d.node_index[3 * k + static_cast<size_t>(j)] = idx[j];
        d.node_weight[3 * k + static_cast<size_t>(j)] = w[j] / sum;
      }
    }
  }
  say(fmt::format("{} control nodes with 3-NN inverse-distance weights", Ns));

  // 5. MLPs: per component, the two posable joints nearest its centroid drive features 0 and 1
  //    (|ω| through relu pairs); expression 0 drives feature 2 on head components; hidden units
  //    16..31 are small random functions feeding features 3..15.
  std::vector<Vec3d> centroid(G, Vec3d::Zero());
  std::vector<int> members(G, 0);
  for (size_t k = 0; k < N; ++k) {
    centroid[component[k]] += samples[k].x;
    ++members[component[k]];
  }
  std::vector<std::array<int, 2>> drivers(G);
  d.uses_expression.assign(G, 0);
  d.mlp_w0.assign(size_t{G} * H * kThetaSize, 0.0f);
  d.mlp_b0.assign(size_t{G} * H, 0.0f);
  d.mlp_w1.assign(size_t{G} * B * H, 0.0f);
  d.mlp_b1.assign(size_t{G} * B, 0.0f);
  const double neck_y = joint(jr, 12).y();
  for (size_t c = 0; c < G; ++c) {
    centroid[c] /= std::max(1, members[c]);
    std::array<std::pair<double, int>, 21> dist;
    for (int j = 1; j <= 21; ++j) dist[static_cast<size_t>(j - 1)] = {(joint(jr, j) - centroid[c]).norm(), j};
    std::sort(dist.begin(), dist.end());
    drivers[c] = {dist[0].second, dist[1].second};
    d.uses_expression[c] = centroid[c].y() > neck_y + 0.06 ? 1 : 0;
    float* w0 = &d.mlp_w0[c * H * kThetaSize];
    float* w1 = &d.mlp_w1[c * B * H];
    for (int dv = 0; dv < 2; ++dv) {
      const int base = 3 * (drivers[c][static_cast<size_t>(dv)] - 1);
      for (int axis = 0; axis < 3; ++axis) {
        for (int sign = 0; sign < 2; ++sign) {
          const size_t h = static_cast<size_t>(6 * dv + 2 * axis + sign);
          w0[h * kThetaSize + static_cast<size_t>(base + axis)] = sign == 0 ? 1.0f : -1.0f;
          w1[static_cast<size_t>(dv) * H + h] = 1.0f;
        }
      }
    }
    w0[12 * kThetaSize + 63] = 1.0f;   // relu(expr0)
    w1[2 * H + 12] = 1.0f;
    for (size_t h = 16; h < H; ++h) {
      for (size_t i = 0; i < kThetaSize; ++i) w0[h * kThetaSize + i] = static_cast<float>(0.15 * rng.normal());
      d.mlp_b0[c * H + h] = static_cast<float>(0.05 * rng.normal());
      for (size_t b = 3; b < B; ++b) w1[b * H + h] = static_cast<float>(0.3 * rng.normal());
    }
  }

  // 6. Dense blendshapes. Fold weight f = exp(-|x - J_driver|² / 2σ²): colour darkens and
  //    Gaussians swell with bending; rotation wrinkles; nodes bulge outwards.
  auto fold = [&](const Vec3d& x, int j) { return std::exp(-(x - joint(jr, j)).squaredNorm() / (2 * 0.055 * 0.055)); };
  const Vec3d mouth(0, 1.573, 0.108);
  d.bs_rotation_index.resize(N);
  d.bs_scale_index.resize(N);
  d.bs_color_index.resize(N);
  std::iota(d.bs_rotation_index.begin(), d.bs_rotation_index.end(), 0u);
  d.bs_scale_index = d.bs_rotation_index;
  d.bs_color_index = d.bs_rotation_index;
  d.bs_rotation.assign(size_t{N} * B * 4, 0.0f);
  d.bs_scale.assign(size_t{N} * B * 3, 0.0f);
  d.bs_color.assign(size_t{N} * B * 3, 0.0f);
  for (size_t k = 0; k < N; ++k) {
    const Sample& s = samples[k];
    const auto& dv = drivers[component[k]];
    for (int f = 0; f < 2; ++f) {
      const double w = fold(s.x, dv[static_cast<size_t>(f)]);
      for (int a = 0; a < 3; ++a) d.bs_color[(k * B + static_cast<size_t>(f)) * 3 + static_cast<size_t>(a)] = static_cast<float>(-0.45 * w * s.color[a]);
      for (int a = 0; a < 2; ++a) d.bs_scale[(k * B + static_cast<size_t>(f)) * 3 + static_cast<size_t>(a)] = static_cast<float>(0.25 * w);
      const double wrinkle = std::sin(s.x.y() * 260 + s.x.x() * 90);
      d.bs_rotation[(k * B + static_cast<size_t>(f)) * 4 + 1] = static_cast<float>(0.35 * w * wrinkle);
      d.bs_rotation[(k * B + static_cast<size_t>(f)) * 4 + 2] = static_cast<float>(0.35 * w * std::cos(s.x.z() * 200));
    }
    if (d.uses_expression[component[k]]) {
      const double m = std::exp(-(s.x - mouth).cwiseProduct(Vec3d(1, 2.5, 1.5)).squaredNorm() / (2 * 0.02 * 0.02));
      for (int a = 0; a < 3; ++a) d.bs_color[(k * B + 2) * 3 + static_cast<size_t>(a)] = static_cast<float>(-0.8 * m * s.color[a]);
    }
    for (size_t b = 3; b < B; ++b) {
      for (int a = 0; a < 3; ++a) d.bs_color[(k * B + b) * 3 + static_cast<size_t>(a)] = static_cast<float>(0.002 * rng.normal());
    }
  }
  d.bs_node.assign(size_t{Ns} * B * 3, 0.0f);
  for (size_t n = 0; n < Ns; ++n) {
    const Sample& s = samples[node_src[n]];
    const auto& dv = drivers[d.node_component[n]];
    for (int f = 0; f < 2; ++f) {
      const double w = fold(s.x, dv[static_cast<size_t>(f)]);
      for (int a = 0; a < 3; ++a) d.bs_node[(n * B + static_cast<size_t>(f)) * 3 + static_cast<size_t>(a)] = static_cast<float>(0.012 * w * s.n[a]);
    }
  }
  say("MLPs and dense blendshapes set");

  // 7. Variance pruning over a spread of poses from the built-in motions.
  if (o.kept_per_attribute < N) {
    std::vector<PoseParams> poses;
    for (const char* name : {"walk", "wave", "squat"}) {
      const auto motion = procedural_motion(name, 2.0, 8.0);
      if (motion) poses.insert(poses.end(), motion->frames.begin(), motion->frames.end());
    }
    auto pruned = prune_blendshapes(d, poses, {o.kept_per_attribute, o.kept_per_attribute, o.kept_per_attribute});
    if (!pruned) return pruned.error();
    d = std::move(*pruned);
    say(fmt::format("pruned blendshapes to {} Gaussians per attribute (variance over {} poses)", o.kept_per_attribute, poses.size()));
  }
  return d;
}

}  // namespace splatcast::core
