#include <firn/domain.hpp>

#include <sstream>

namespace firn {

namespace {
constexpr const char* axis_name[3] = {"x", "y", "z"};
}

std::string to_string(DomainFace face) {
  switch (face) {
    case DomainFace::open: return "open";
    case DomainFace::remove: return "remove";
    case DomainFace::periodic: return "periodic";
  }
  return "?";
}

bool Domain::bounded() const {
  for (DomainFace f : faces)
    if (f != DomainFace::open) return true;
  return false;
}

PeriodicBox Domain::periodic_box() const {
  PeriodicBox box;
  box.origin = min;
  for (int a = 0; a < 3; ++a)
    if (periodic(a)) box.length[a] = max[a] - min[a];
  return box;
}

bool Domain::removes(const Vec3& x) const {
  for (int a = 0; a < 3; ++a) {
    if (face(a, false) == DomainFace::remove && !(x[a] >= min[a])) return true;  // NaN: removed too
    if (face(a, true) == DomainFace::remove && !(x[a] <= max[a])) return true;
  }
  return false;
}

std::string Domain::face_outside(const Vec3& x) const {
  for (int a = 0; a < 3; ++a) {
    if (face(a, false) != DomainFace::open && !(x[a] >= min[a])) return std::string(axis_name[a]) + " min";
    if (face(a, true) != DomainFace::open && !(x[a] <= max[a])) return std::string(axis_name[a]) + " max";
  }
  return "";
}

void Domain::validate() const {
  for (int a = 0; a < 3; ++a) {
    const bool lower = face(a, false) == DomainFace::periodic, upper = face(a, true) == DomainFace::periodic;
    if (lower != upper)
      throw Error(std::string("domain: the ") + axis_name[a] + " axis is periodic on one face only: a periodic axis " +
                  "is periodic on both faces");
    const bool used = face(a, false) != DomainFace::open || face(a, true) != DomainFace::open;
    if (used && !(std::isfinite(min[a]) && std::isfinite(max[a]) && min[a] < max[a])) {
      std::ostringstream o;
      o << "domain: " << axis_name[a] << " runs from " << min[a] << " to " << max[a]
        << " m; its faces are not both open, so it needs min < max";
      throw Error(o.str());
    }
  }
}

std::string Domain::describe() const {
  if (!bounded()) return "unbounded (every face open)";
  std::ostringstream o;
  for (int a = 0; a < 3; ++a) {
    if (a > 0) o << ", ";
    const DomainFace lo = face(a, false), hi = face(a, true);
    o << axis_name[a] << " " << to_string(lo);
    if (hi != lo) o << "/" << to_string(hi);
    if (lo != DomainFace::open || hi != DomainFace::open) o << " [" << min[a] << ", " << max[a] << "] m";
  }
  return o.str();
}

}  // namespace firn
