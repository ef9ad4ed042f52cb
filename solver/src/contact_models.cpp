#include <firn/contact_models.hpp>

#include <cmath>

namespace firn {

RollingModel rolling_model_from(const std::string& name) {
  if (name == "none") return RollingModel::none;
  if (name == "epsd") return RollingModel::epsd;
  if (name == "epsd2") return RollingModel::epsd2;
  if (name == "cdt") return RollingModel::cdt;
  throw Error("unknown rolling model '" + name + "' (known: " + rolling_model_names() + ")");
}

std::string rolling_model_names() { return "none, epsd, epsd2, cdt"; }

}  // namespace firn
