// The rater: where an object ends up, against where the user wants it, as a Likert score.
#include "harness/rater.h"

namespace hitf::harness {

int RegionDistance(char a, char b) {
  const int ia = a - 'A', ib = b - 'A';
  return std::abs(ia / 3 - ib / 3) + std::abs(ia % 3 - ib % 3);
}

int LikertOfDistance(int distance) { return distance == 0 ? 5 : distance == 1 ? 4 : distance == 2 ? 2 : 1; }

Rating Rate(const UserProfile& user, const sim::ObjectInfo& object, const sim::ObjectState& rest, bool placed) {
  Rating r;
  r.preferred = user.PreferredRegion(object);
  r.rest = rest.on_desk && rest.region ? *rest.region : 0;
  if (!placed) {
    r.reason = "not placed";
    return r;
  }
  if (!rest.on_desk || !rest.region) {
    r.reason = "left the desk";
    return r;
  }
  if (!rest.upright) {
    r.reason = "fell over";
    return r;
  }
  r.distance = RegionDistance(r.rest, r.preferred);
  r.likert = LikertOfDistance(r.distance);
  r.reason = "placed";
  return r;
}

}  // namespace hitf::harness
