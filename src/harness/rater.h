// hitf_harness: the rater, which turns where an object ends up into the user's Likert score.
#pragma once

#include <string>

#include "harness/users.h"
#include "sim/sim.h"

namespace hitf::harness {

/// A user's rating of one placement.
struct Rating {
  int likert = 1;          // 1..5
  int distance = -1;       // Manhattan distance on the 3x3 grid; -1 when not on the desk or not placed
  char preferred = 0;      // the user's preferred region
  char rest = 0;           // where the object came to rest (0 off the desk)
  std::string reason;      // "placed", "not placed", "left the desk", "fell over"
};

/// Likert from the distance d between the rest region and the preferred one: d = 0 -> 5,
/// 1 -> 4, 2 -> 2, >= 3 -> 1; 1 if it was not placed, left the desk or fell over.
Rating Rate(const UserProfile& user, const sim::ObjectInfo& object, const sim::ObjectState& rest, bool placed);
/// The Manhattan distance between two region letters of the 3x3 grid A-I.
int RegionDistance(char a, char b);
/// The rater's Likert for a grid distance: 0 -> 5, 1 -> 4, 2 -> 2, >= 3 -> 1.
int LikertOfDistance(int distance);

}  // namespace hitf::harness
