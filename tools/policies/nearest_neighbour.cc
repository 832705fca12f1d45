// A nearest-neighbour placement policy in C++, the same logic as nearest_neighbour.py: the new
// object goes where its most similar known object is (the user's history if the query has one,
// else the desk's objects; 2 points per equal attribute tag, 1 per shared name word; the latest
// best wins). Built as build/tools/policies/nearest_neighbour; run it with
//   build/hitf ablation --backend exec --policy-cmd build/tools/policies/nearest_neighbour
#include <algorithm>
#include <cctype>
#include <iostream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

using nlohmann::json;

std::set<std::string> Words(const std::string& name) {
  std::set<std::string> out;
  std::string word;
  for (char c : name + " ") {
    if (c == ' ' || c == '_' || c == '-') {
      if (!word.empty()) out.insert(word);
      word.clear();
    } else {
      word += char(std::tolower(static_cast<unsigned char>(c)));
    }
  }
  return out;
}

int Similarity(const json& a, const json& b) {
  int score = 0;
  const json tags_a = a.value("tags", json::object()), tags_b = b.value("tags", json::object());
  for (const auto& [key, value] : tags_a.items()) score += 2 * (tags_b.value(key, json()) == value);
  const auto words_b = Words(b["name"].get<std::string>());
  for (const auto& w : Words(a["name"].get<std::string>())) score += int(words_b.count(w));
  return score;
}

json Decide(const json& query) {
  json desk = json::array(), known = json::array();
  const json current = query.value("current_objects", json::array()), history = query.value("history", json::array());
  for (const auto& o : current) {
    if (!o.value("location", "").empty()) desk.push_back(o);
  }
  for (const auto& h : history) {
    known.push_back({{"name", h["object"]}, {"tags", h.value("tags", json::object())}, {"location", h["location"]}});
  }
  if (known.empty()) known = desk;
  if (known.empty()) return {{"error", "nothing known to compare with"}};
  const json* best = nullptr;
  int best_score = -1;
  for (const auto& o : known) {
    const int score = Similarity(query["query"], o);
    if (score >= best_score) best = &o, best_score = score;
  }
  std::string location = (*best)["location"];
  const json candidates = query.value("candidates", json::array());
  if (!candidates.empty() && std::find(candidates.begin(), candidates.end(), location) == candidates.end()) location = candidates[0];
  json answer = {{"location", location}, {"rationale", "most like " + (*best)["name"].get<std::string>() + " (score " + std::to_string(best_score) + ")"}};
  for (const auto& o : desk) {
    if (o["location"] == location) {
      answer["next_to"] = o["name"];
      break;
    }
  }
  return answer;
}

int main() {
  std::string line;
  if (!std::getline(std::cin, line)) return 1;
  const json hello = json::parse(line);
  if (hello.value("protocol", "") != "hitf-policy" || hello.value("version", 0) != 1) {
    std::cerr << "nearest_neighbour: unexpected handshake " << line << "\n";
    return 1;
  }
  std::cout << json{{"protocol", "hitf-policy"}, {"version", 1}, {"name", "nearest_neighbour (C++)"}}.dump() << std::endl;
  while (std::getline(std::cin, line)) {
    const json query = json::parse(line);
    json answer = Decide(query);
    answer["id"] = query["id"];
    std::cout << answer.dump() << std::endl;  // one line, flushed
  }
  return 0;
}
