#include "sigmad/proto/update_frame.h"

#include <array>
#include <cstdint>
#include <string_view>
#include <utility>

#include "plain_json_scanner.h"
#include "sigmad/graph/factor_type.h"
#include "sigmad/proto/factor_json.h"

namespace sigmad {
namespace {

using proto_internal::PlainJsonScanner;

constexpr std::size_t kMaxIdBytes = 256;  // as messages.cpp's Id

// Up to N numbers as written, for the checks that need the type first (a
// factor's members come in any order).
template <std::size_t N, typename T>
struct Values {
  std::array<T, N> v{};
  std::size_t n = 0;
};

// Every member of an object: `member(name)` reads the value of a member it
// knows, else returns false.
template <typename F>
bool Members(PlainJsonScanner& s, F member) {
  if (!s.Consume('{')) return false;
  if (s.Consume('}')) return true;
  do {
    std::string_view name;
    if (!s.String(&name) || !s.Consume(':') || !member(name)) return false;
  } while (s.Consume(','));
  return s.Consume('}');
}

// Every element of an array: `element()` reads one.
template <typename F>
bool Elements(PlainJsonScanner& s, F element) {
  if (!s.Consume('[')) return false;
  if (s.Consume(']')) return true;
  do {
    if (!element()) return false;
  } while (s.Consume(','));
  return s.Consume(']');
}

// Marks bit in *seen; false if it was marked already (a duplicate member).
bool First(unsigned bit, unsigned* seen) {
  if (*seen & bit) return false;
  *seen |= bit;
  return true;
}

template <std::size_t N>
bool NumberList(PlainJsonScanner& s, Values<N, double>* out) {
  return Elements(s, [&] { return out->n < N && s.Number(&out->v[out->n++]); });
}

bool Pose(PlainJsonScanner& s, std::optional<SE2>* out) {
  Values<3, double> xyt;
  if (!NumberList(s, &xyt) || xyt.n != 3) return false;
  *out = PoseFromXyTheta(xyt.v[0], xyt.v[1], xyt.v[2]);
  return true;
}

bool ReadPose(PlainJsonScanner& s, PoseIn* out) {
  enum : unsigned { kKey = 1, kGuess = 2, kGt = 4, kT = 8 };
  unsigned seen = 0;
  const bool ok = Members(s, [&](std::string_view name) {
    if (name == "key") return First(kKey, &seen) && s.Unsigned(&out->key);
    if (name == "guess") return First(kGuess, &seen) && Pose(s, &out->guess);
    if (name == "gt") return First(kGt, &seen) && Pose(s, &out->gt);
    if (name == "t") {
      double t = 0.0;
      if (!First(kT, &seen) || !s.Number(&t)) return false;
      out->t = t;
      return true;
    }
    return false;
  });
  return ok && (seen & kKey);
}

// A factor's members as written, before its type is known.
struct RawFactor {
  std::string_view type;
  Values<2, std::uint64_t> keys;
  Values<3, double> z;
  bool z_scalar = false;
  Values<3, double> sigmas;
  std::uint64_t beacon = 0;
  unsigned seen = 0;
};
enum : unsigned { kType = 1, kKeys = 2, kZ = 4, kSigmas = 8, kBeacon = 16 };

bool ReadRawFactor(PlainJsonScanner& s, RawFactor* f) {
  return Members(s, [&](std::string_view name) {
    if (name == "type") return First(kType, &f->seen) && s.String(&f->type);
    if (name == "keys") {
      return First(kKeys, &f->seen) && Elements(s, [&] {
               return f->keys.n < 2 && s.Unsigned(&f->keys.v[f->keys.n++]);
             });
    }
    if (name == "z") {
      if (!First(kZ, &f->seen)) return false;
      f->z_scalar = !s.Next('[');
      if (!f->z_scalar) return NumberList(s, &f->z);
      f->z.n = 1;
      return s.Number(&f->z.v[0]);
    }
    if (name == "sigmas") {
      return First(kSigmas, &f->seen) && NumberList(s, &f->sigmas);
    }
    if (name == "beacon") {
      return First(kBeacon, &f->seen) && s.Unsigned(&f->beacon);
    }
    return false;  // "features" and anything unknown
  });
}

SE2 Z(const RawFactor& f) {
  return PoseFromXyTheta(f.z.v[0], f.z.v[1], f.z.v[2]);
}

// The factor FactorFromJson reads (no model, no beacon table), when `f` is
// one it reads without an error; else false.
bool MakeFactor(const RawFactor& f, FactorIn* out) {
  const std::optional<FactorType> type = ParseFactorType(f.type);
  if (!type || !(f.seen & kKeys) || !(f.seen & kZ)) return false;
  if (FactorIs3d(*type)) return false;  // the full reader says why
  const auto dim = static_cast<std::size_t>(FactorDim(*type));
  const bool scalar =
      *type == FactorType::kRange || *type == FactorType::kHeading;
  const bool beacon = (f.seen & kBeacon) != 0;
  const bool bearing_range = *type == FactorType::kBearingRange;
  // A bearing_range names a beacon (one key) or another pose (two).
  const std::size_t arity = bearing_range && beacon ? 1 : FactorArity(*type);
  if (f.keys.n != arity || f.z_scalar != scalar || (!scalar && f.z.n != dim) ||
      (beacon && *type != FactorType::kRange && !bearing_range) ||
      (!beacon && *type == FactorType::kRange) ||
      f.beacon > static_cast<std::uint64_t>(INT32_MAX)) {
    return false;
  }
  DiagonalNoise noise = DiagonalNoise::Isotropic(static_cast<int>(dim), 1.0);
  out->has_sigmas = (f.seen & kSigmas) != 0;
  if (out->has_sigmas) {
    if (f.sigmas.n != dim) return false;
    Eigen::VectorXd sigmas(static_cast<Eigen::Index>(dim));
    for (std::size_t i = 0; i < dim; ++i) {
      if (!(f.sigmas.v[i] > 0.0)) return false;
      sigmas[static_cast<Eigen::Index>(i)] = f.sigmas.v[i];
    }
    noise = DiagonalNoise(sigmas);
  }
  const Key k0 = f.keys.v[0];
  switch (*type) {
    case FactorType::kBearingRange:
      if (!(f.z.v[1] >= 0.0)) return false;
      out->factor = beacon ? Factor::BearingRangeToBeacon(
                                 k0, static_cast<std::int32_t>(f.beacon),
                                 Vector2::Zero(), f.z.v[0], f.z.v[1], noise)
                           : Factor::BearingRange(k0, f.keys.v[1], f.z.v[0],
                                                  f.z.v[1], noise);
      return true;
    case FactorType::kOdom:
      out->factor = Factor::Odom(k0, f.keys.v[1], Z(f), noise);
      return true;
    case FactorType::kBetween:
      out->factor = Factor::Between(k0, f.keys.v[1], Z(f), noise);
      return true;
    case FactorType::kGps:
      out->factor = Factor::Gps(k0, Z(f), noise);
      return true;
    case FactorType::kPrior:
      out->factor = Factor::Prior(k0, Z(f), noise);
      return true;
    case FactorType::kGpsXy:
      out->factor = Factor::GpsXy(k0, Vector2(f.z.v[0], f.z.v[1]), noise);
      return true;
    case FactorType::kHeading:
      out->factor = Factor::Heading(k0, f.z.v[0], noise);
      return true;
    case FactorType::kRange:
      if (!(f.z.v[0] >= 0.0)) return false;
      out->factor = Factor::Range(k0, static_cast<std::int32_t>(f.beacon),
                                  Vector2::Zero(), f.z.v[0], noise);
      return true;
    default:
      return false;
  }
}

bool ReadParams(PlainJsonScanner& s, SessionUpdateParams* out) {
  enum : unsigned { kSession = 1, kPoses = 2, kFactors = 4 };
  unsigned seen = 0;
  const bool ok = Members(s, [&](std::string_view name) {
    if (name == "session") {
      std::string_view id;
      if (!First(kSession, &seen) || !s.String(&id) || id.empty() ||
          id.size() > kMaxIdBytes) {
        return false;
      }
      out->session = id;
      return true;
    }
    if (name == "poses") {
      return First(kPoses, &seen) && Elements(s, [&] {
               PoseIn pose;
               if (!ReadPose(s, &pose)) return false;
               // Consecutive keys, as ParseSessionUpdateParams checks.
               if (!out->poses.empty() &&
                   pose.key != out->poses.back().key + 1) {
                 return false;
               }
               out->poses.push_back(std::move(pose));
               return true;
             });
    }
    if (name == "factors") {
      // A request of one pose carries a few: one allocation, not two.
      out->factors.reserve(4);
      return First(kFactors, &seen) && Elements(s, [&] {
               RawFactor raw;
               FactorIn factor;
               if (!ReadRawFactor(s, &raw) || !MakeFactor(raw, &factor)) {
                 return false;
               }
               out->factors.push_back(std::move(factor));
               return true;
             });
    }
    return false;
  });
  return ok && (seen & kSession);
}

// The id as the DOM parser reads it, for the ids of the common shape.
bool ReadId(PlainJsonScanner& s, nlohmann::json* id) {
  if (s.Next('"')) {
    std::string_view text;
    if (!s.String(&text)) return false;
    *id = std::string(text);
    return true;
  }
  if (s.Next('n')) {
    *id = nullptr;
    return s.Null();
  }
  std::uint64_t number = 0;
  if (!s.Unsigned(&number)) return false;
  *id = number;
  return true;
}

bool ReadFrame(PlainJsonScanner& s, UpdateFrame* out) {
  enum : unsigned { kJsonrpc = 1, kId = 2, kMethod = 4, kParams = 8 };
  unsigned seen = 0;
  const bool ok = Members(s, [&](std::string_view name) {
    std::string_view text;
    if (name == "jsonrpc") {
      return First(kJsonrpc, &seen) && s.String(&text) && text == "2.0";
    }
    if (name == "method") {
      return First(kMethod, &seen) && s.String(&text) &&
             text == "session.update";
    }
    if (name == "id") return First(kId, &seen) && ReadId(s, &out->id);
    if (name == "params") {
      return First(kParams, &seen) && ReadParams(s, &out->params);
    }
    return false;
  });
  return ok && seen == (kJsonrpc | kId | kMethod | kParams) && s.AtEnd();
}

}  // namespace

std::optional<UpdateFrame> ReadUpdateFrame(std::string_view frame,
                                           int max_depth) {
  if (max_depth < kUpdateFrameDepth) return std::nullopt;
  try {
    PlainJsonScanner scanner(frame);
    UpdateFrame out;
    if (!ReadFrame(scanner, &out)) return std::nullopt;
    return out;
  } catch (...) {
    // A constructor's check (a factor's keys, its noise): the strict path
    // finds it too and says what is wrong.
    return std::nullopt;
  }
}

}  // namespace sigmad
