// versor conformance adapter for Eigen (Quaterniond, AngleAxisd, Matrix3d), speaking the
// `versor conformance --exec` protocol (docs/conformance.md, section 3) on stdin/stdout.
//
// Eigen's Quaterniond(w, x, y, z) constructor takes the scalar first (its storage is x, y, z,
// w); Matrix3d is indexed (row, col). Quaternions used as rotations go through Eigen's own
// normalized() first, as the contract normalises and Eigen's rotation code assumes unit
// quaternions. Built with -DNDEBUG, as programs ship it (Eigen's asserts are debug-only).

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cmath>
#include <functional>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

using json = nlohmann::json;
using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

struct Unsupported {
  std::string why;
};

// A request the library cannot be called with: skipped, since there is nothing to call.
struct Malformed {
  std::string why;
};

// ---------------------------------------------------------------- reading the wire
static double num(const json& x, const std::string& at) {
  if (x.is_number()) return x.get<double>();
  if (x.is_string()) {
    const auto s = x.get<std::string>();
    if (s == "NaN") return std::nan("");
    if (s == "Infinity") return INFINITY;
    if (s == "-Infinity") return -INFINITY;
  }
  throw Malformed{at + ": not a number"};
}

static void fields(const json& in, const std::set<std::string>& req,
                   const std::set<std::string>& opt = {}) {
  if (!in.is_object()) throw Malformed{"the input is not an object"};
  for (const auto& [k, _] : in.items()) {
    if (!req.count(k) && !opt.count(k)) throw Malformed{"unknown field " + k};
  }
  for (const auto& k : req) {
    if (!in.contains(k)) throw Malformed{"missing field " + k};
  }
}

static Quaterniond quat(const json& in, const std::string& k) {
  const json& q = in.at(k);
  if (!q.is_object() || q.size() != 4 || !q.contains("w") || !q.contains("x") ||
      !q.contains("y") || !q.contains("z")) {
    throw Malformed{k + ": a quaternion is an object with exactly w, x, y, z"};
  }
  return Quaterniond(num(q["w"], k + ".w"), num(q["x"], k + ".x"), num(q["y"], k + ".y"),
                     num(q["z"], k + ".z"));
}

static Quaterniond rot(const json& in, const std::string& k) { return quat(in, k).normalized(); }

static Vector3d vec(const json& v, const std::string& at) {
  if (!v.is_array() || v.size() != 3) throw Malformed{at + ": not 3 numbers"};
  return Vector3d(num(v[0], at), num(v[1], at), num(v[2], at));
}

static std::vector<Vector3d> vecs(const json& v, const std::string& at) {
  if (!v.is_array()) throw Malformed{at + ": not a list"};
  std::vector<Vector3d> out;
  for (const auto& x : v) out.push_back(vec(x, at));
  return out;
}

static bool flag(const json& in, const std::string& k, bool dflt = false) {
  if (!in.contains(k)) return dflt;
  if (!in[k].is_boolean()) throw Malformed{k + ": not a boolean"};
  return in[k].get<bool>();
}

static double t_num(const json& in, const std::string& k) { return num(in.at(k), k); }

static std::string seq_str(const json& in) {
  if (!in.at("seq").is_string()) throw Malformed{"seq: not a string"};
  return in["seq"].get<std::string>();
}

// ---------------------------------------------------------------- writing answers
// JSON has no NaN or infinity: they go out as the corpus writes them, as strings (nlohmann
// would write null), so that a non-finite answer reaches the judge as what it is.
static json n(double x) {
  if (std::isfinite(x)) return x;
  if (std::isnan(x)) return "NaN";
  return x > 0 ? "Infinity" : "-Infinity";
}

static json qv(const Quaterniond& q) {
  return {{"w", n(q.w())}, {"x", n(q.x())}, {"y", n(q.y())}, {"z", n(q.z())}};
}

static json quaternion(const Quaterniond& q) { return {{"quaternion", qv(q)}}; }

static json v3(const Vector3d& v) { return json::array({n(v.x()), n(v.y()), n(v.z())}); }

static const double kPi = 3.14159265358979323846;
static double to_rad(double x, bool deg) { return deg ? x * (kPi / 180.0) : x; }
static double to_deg(double x, bool deg) { return deg ? x * (180.0 / kPi) : x; }

// ---------------------------------------------------------------- Euler sequences
// versor's syntax (docs/conventions.md): three letters, UPPER = intrinsic, lower = extrinsic,
// no two adjacent equal. Extrinsic "abc" with [p, q, r] is intrinsic "CBA" with [r, q, p].
struct Seq {
  int axes[3];
  bool intrinsic;
};

static Seq parse_seq(const std::string& s) {
  bool upper = s.size() == 3, lower = s.size() == 3;
  for (char c : s) {
    upper = upper && (c == 'X' || c == 'Y' || c == 'Z');
    lower = lower && (c == 'x' || c == 'y' || c == 'z');
  }
  if (!(upper || lower) || s[0] == s[1] || s[1] == s[2]) {
    throw Unsupported{s + " is no sequence of axes Eigen could be given"};
  }
  Seq q{};
  for (int i = 0; i < 3; ++i) q.axes[i] = std::tolower(s[i]) - 'x';
  q.intrinsic = upper;
  return q;
}

// ---------------------------------------------------------------- batches, item by item
// Eigen has no batch API for these: a batch is the single operation in a loop, which is what a
// user writes. Splitting the flat arrays is wire work; a length that is no whole number of
// items, or counts that neither match nor broadcast, have no library form (skipped).
static std::vector<double> nums(const json& v, const std::string& at) {
  if (!v.is_array()) throw Malformed{at + ": not a list"};
  std::vector<double> out;
  for (const auto& x : v) out.push_back(num(x, at));
  return out;
}

static bool xyzw(const json& in) {
  if (!in.contains("layout")) return false;
  if (in["layout"] == "xyzw") return true;
  if (in["layout"] == "wxyz") return false;
  throw Malformed{"layout: not a layout"};
}

static std::vector<Quaterniond> quats(const std::vector<double>& xs, bool l, const std::string& f) {
  if (xs.size() % 4) throw Unsupported{f + ": no whole number of quaternions: no library form"};
  std::vector<Quaterniond> out;
  for (size_t i = 0; i < xs.size(); i += 4) {
    out.push_back(l ? Quaterniond(xs[i + 3], xs[i], xs[i + 1], xs[i + 2])
                    : Quaterniond(xs[i], xs[i + 1], xs[i + 2], xs[i + 3]));
  }
  return out;
}

static size_t count(size_t a, size_t b) {
  if (a == b || b == 1) return a;
  if (a == 1) return b;
  throw Unsupported{"counts that neither match nor broadcast: no library form"};
}

// ---------------------------------------------------------------- the operations
using Handler = std::function<json(const json&)>;

static const std::map<std::string, Handler>& handlers() {
  static const std::map<std::string, Handler> h = {
      {"compose",
       [](const json& in) {
         fields(in, {"a", "b"}, {"layout"});
         const bool l = xyzw(in);
         const auto a = quats(nums(in["a"], "a"), l, "a"), b = quats(nums(in["b"], "b"), l, "b");
         const size_t k = count(a.size(), b.size());
         json out = json::array();
         for (size_t i = 0; i < k; ++i) {
           const Quaterniond q = a[std::min(i, a.size() - 1)] * b[std::min(i, b.size() - 1)];
           for (double c : l ? std::vector<double>{q.x(), q.y(), q.z(), q.w()}
                             : std::vector<double>{q.w(), q.x(), q.y(), q.z()}) {
             out.push_back(n(c));
           }
         }
         return json{{"quaternions", out}};
       }},
      {"rotate_vectors",
       [](const json& in) {
         fields(in, {"quaternions", "vectors"}, {"layout"});
         const auto q = quats(nums(in["quaternions"], "quaternions"), xyzw(in), "quaternions");
         const auto vs = nums(in["vectors"], "vectors");
         if (vs.size() % 3) throw Unsupported{"vectors: no whole number of vectors: no library form"};
         const size_t nv = vs.size() / 3, k = count(q.size(), nv);
         json out = json::array();
         for (size_t i = 0; i < k; ++i) {
           const size_t j = std::min(i, nv - 1);
           const Vector3d r = q[std::min(i, q.size() - 1)].normalized() *
                              Vector3d(vs[3 * j], vs[3 * j + 1], vs[3 * j + 2]);
           for (int c = 0; c < 3; ++c) out.push_back(n(r[c]));
         }
         return json{{"vectors", out}};
       }},
      {"multiply",
       [](const json& in) {
         fields(in, {"a", "b"});
         return quaternion(quat(in, "a") * quat(in, "b"));
       }},
      {"conjugate",
       [](const json& in) {
         fields(in, {"q"});
         return quaternion(quat(in, "q").conjugate());
       }},
      {"norm",
       [](const json& in) {
         fields(in, {"q"});
         return json{{"norm", n(quat(in, "q").norm())}};
       }},
      {"normalize",
       [](const json& in) {
         fields(in, {"q"});
         return quaternion(quat(in, "q").normalized());
       }},
      {"inverse",
       [](const json& in) {
         fields(in, {"q"});
         return quaternion(quat(in, "q").inverse());
       }},
      {"divide_left",
       [](const json& in) {
         fields(in, {"a", "b"});
         return quaternion(quat(in, "a").inverse() * quat(in, "b"));
       }},
      {"divide_right",
       [](const json& in) {
         fields(in, {"a", "b"});
         return quaternion(quat(in, "a") * quat(in, "b").inverse());
       }},
      {"dot",
       [](const json& in) {
         fields(in, {"a", "b"});
         return json{{"dot", n(quat(in, "a").dot(quat(in, "b")))}};
       }},
      {"rotate_vector",
       [](const json& in) {
         fields(in, {"q", "v"});
         return json{{"vector", v3(rot(in, "q") * vec(in["v"], "v"))}};
       }},
      {"relative",
       [](const json& in) {
         fields(in, {"a", "b"});
         return quaternion(rot(in, "a").inverse() * rot(in, "b"));
       }},
      {"angular_distance",
       [](const json& in) {
         fields(in, {"a", "b"}, {"degrees"});
         const double angle = rot(in, "a").angularDistance(rot(in, "b"));
         return json{{"angle", n(to_deg(angle, flag(in, "degrees")))}};
       }},
      {"slerp",
       [](const json& in) {
         fields(in, {"q0", "q1", "t"}, {"shortest"});
         if (!flag(in, "shortest", true)) {
           throw Unsupported{"Eigen's slerp always takes the shortest path"};
         }
         return quaternion(rot(in, "q0").slerp(t_num(in, "t"), rot(in, "q1")));
       }},
      {"align_vectors",
       [](const json& in) {
         fields(in, {"a", "b"}, {"weights"});
         if (in.contains("weights")) throw Unsupported{"Eigen's FromTwoVectors takes no weights"};
         const auto a = vecs(in["a"], "a"), b = vecs(in["b"], "b");
         if (a.size() != 1 || b.size() != 1) {
           throw Unsupported{"Eigen aligns one pair of vectors (FromTwoVectors), not a set"};
         }
         const Quaterniond q = Quaterniond::FromTwoVectors(b[0], a[0]);
         // the residual of Eigen's own rotation, |a - R b|
         return json{{"quaternion", qv(q)}, {"rssd", n((a[0] - q * b[0]).norm())}};
       }},
      {"from_axis_angle",
       [](const json& in) {
         fields(in, {"axis", "angle"}, {"degrees"});
         const Vector3d axis = vec(in["axis"], "axis").normalized();
         const double angle = to_rad(t_num(in, "angle"), flag(in, "degrees"));
         return quaternion(Quaterniond(AngleAxisd(angle, axis)));
       }},
      {"to_axis_angle",
       [](const json& in) {
         fields(in, {"q"}, {"degrees"});
         const AngleAxisd aa(rot(in, "q"));
         return json{{"axis", v3(aa.axis())}, {"angle", n(to_deg(aa.angle(), flag(in, "degrees")))}};
       }},
      {"from_matrix",
       [](const json& in) {
         fields(in, {"matrix"}, {"orthonormalize", "tolerance"});
         if (flag(in, "orthonormalize")) throw Unsupported{"Eigen's Quaternion(Matrix3) does not orthonormalise"};
         if (in.contains("tolerance")) throw Unsupported{"Eigen never checks a matrix: no tolerance"};
         const json& m = in["matrix"];
         if (!m.is_array() || m.size() != 3) throw Malformed{"matrix: not 3 rows"};
         Matrix3d r;
         for (int i = 0; i < 3; ++i) r.row(i) = vec(m[i], "matrix").transpose();
         return quaternion(Quaterniond(r));
       }},
      {"to_matrix",
       [](const json& in) {
         fields(in, {"q"});
         const Matrix3d m = rot(in, "q").toRotationMatrix();
         json rows = json::array();
         for (int i = 0; i < 3; ++i) rows.push_back(v3(m.row(i).transpose()));
         return json{{"matrix", rows}};
       }},
      {"from_euler",
       [](const json& in) {
         fields(in, {"seq", "angles"}, {"degrees"});
         const Seq s = parse_seq(seq_str(in));
         const Vector3d ang = vec(in["angles"], "angles");
         const bool deg = flag(in, "degrees");
         // Eigen's documented idiom: a product of AngleAxis about unit axes. Intrinsic
         // sequences multiply in sequence order, extrinsic ones in reverse.
         Quaterniond q = Quaterniond::Identity();
         for (int k = 0; k < 3; ++k) {
           const int i = s.intrinsic ? k : 2 - k;
           q = q * Quaterniond(AngleAxisd(to_rad(ang[i], deg), Vector3d::Unit(s.axes[i])));
         }
         return quaternion(q);
       }},
      {"to_euler",
       [](const json& in) {
         fields(in, {"q", "seq"}, {"degrees"});
         const Seq s = parse_seq(seq_str(in));
         const bool deg = flag(in, "degrees");
         const Matrix3d m = rot(in, "q").toRotationMatrix();
         // eulerAngles(a0, a1, a2) answers the intrinsic sequence a0 a1 a2
         Vector3d e = s.intrinsic ? m.eulerAngles(s.axes[0], s.axes[1], s.axes[2])
                                  : m.eulerAngles(s.axes[2], s.axes[1], s.axes[0]);
         if (!s.intrinsic) std::swap(e[0], e[2]);
         // Eigen reports no gimbal lock: derived from its own middle angle with the
         // contract's 1e-7 rad threshold
         const bool proper = s.axes[0] == s.axes[2];
         const double mid = e[1];
         const bool lock = proper ? (std::abs(mid) <= 1e-7 || std::abs(mid - kPi) <= 1e-7 ||
                                     std::abs(mid + kPi) <= 1e-7)
                                  : std::abs(std::abs(mid) - kPi / 2) <= 1e-7;
         return json{{"angles", json::array({n(to_deg(e[0], deg)), n(to_deg(e[1], deg)),
                                             n(to_deg(e[2], deg))})},
                     {"gimbal_lock", lock}};
       }},
  };
  return h;
}

static json answer(const std::string& line) {
  json req;
  try {
    req = json::parse(line);
  } catch (const std::exception& e) {
    return {{"error", "malformed_request"}, {"detail", std::string("not JSON: ") + e.what()}};
  }
  const std::string op = req.value("op", "");
  if (op == "about") {
    return {{"library", "eigen"},
            {"version", std::to_string(EIGEN_WORLD_VERSION) + "." +
                            std::to_string(EIGEN_MAJOR_VERSION) + "." +
                            std::to_string(EIGEN_MINOR_VERSION)},
            {"language", "c++"},
            {"adapter", "0.1"}};
  }
  const auto& h = handlers();
  const auto it = h.find(op);
  if (it == h.end()) return {{"unsupported", true}, {"reason", "Eigen has no " + op}};
  try {
    return it->second(req.contains("input") ? req["input"] : json());
  } catch (const Unsupported& u) {
    return {{"unsupported", true}, {"reason", u.why}};
  } catch (const Malformed& m) {
    return {{"unsupported", true},
            {"reason", "malformed request (" + m.why +
                           "): the library takes typed arguments, so there is nothing to call"}};
  } catch (const std::exception& e) {
    return {{"error", "raised"}, {"detail", e.what()}};
  }
}

int main() {
  std::ios::sync_with_stdio(false);
  std::string line;
  while (std::getline(std::cin, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::cout << answer(line).dump() << '\n' << std::flush;
  }
}
