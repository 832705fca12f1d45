// hitf db: inspect and manage the persistent per-user store.
#include <iomanip>
#include <iostream>
#include <optional>

#include "app/internal/args.h"
#include "app/internal/commands.h"
#include "memory/memory.h"

namespace hitf::app {
namespace {

std::string RegionText(char r) { return r ? std::string(1, r) : std::string("-"); }

nlohmann::json FrequencyJson(const memory::RegionFrequency& freq) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, regions] : freq) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& r : regions) {
      list.push_back({{"region", std::string(1, r.region)}, {"count", r.count}, {"last_seen_unix_s", r.last_seen_unix_s}});
    }
    j[name] = {{"argmax", regions.empty() ? "" : std::string(1, regions.front().region)}, {"regions", list}};
  }
  return j;
}

void PrintUsers(memory::Store& store, bool json) {
  const auto users = store.Users();
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& u : users) {
      out.push_back({{"user_id", u.user_id}, {"display_name", u.display_name}, {"created_unix_s", u.created_unix_s},
                     {"consent_history", u.consent_history}, {"consent_biometric", u.consent_biometric}});
    }
    std::cout << JsonText(out, 2) << "\n";
    return;
  }
  for (const auto& u : users) {
    std::cout << std::left << std::setw(16) << u.user_id << std::setw(20) << u.display_name << "history consent "
              << (u.consent_history ? "yes" : "no") << ", biometric consent " << (u.consent_biometric ? "yes" : "no") << "\n";
  }
  std::cout << users.size() << " users\n";
}

void PrintHistory(memory::Store& store, const std::string& user, bool json) {
  const auto records = store.History(user);
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : records) out.push_back(memory::RecordJson(r));
    std::cout << JsonText(out, 2) << "\n";
    return;
  }
  for (const auto& r : records) {
    std::cout << "record " << r.record_id << " episode '" << r.episode << "', " << r.items.size() << " items:\n";
    for (const auto& it : r.items) {
      std::cout << "  " << std::left << std::setw(28) << it.object_name << " region " << RegionText(it.region) << std::fixed
                << std::setprecision(3) << "  (" << it.x_m << ", " << it.y_m << ", " << it.z_m << ")\n";
    }
  }
  std::cout << records.size() << " snapshots\n";
}

void PrintFrequency(memory::Store& store, const std::string& user, bool json) {
  const auto freq = store.Frequency(user);
  if (json) {
    std::cout << JsonText(FrequencyJson(freq), 2) << "\n";
    return;
  }
  for (const auto& [name, regions] : freq) {
    std::cout << std::left << std::setw(28) << name;
    for (const auto& r : regions) std::cout << " " << r.region << ":" << r.count;
    std::cout << "   -> " << regions.front().region << "\n";
  }
}

void PrintStats(memory::Store& store, bool json) {
  const auto st = store.Stats();
  if (json) {
    std::cout << nlohmann::json{{"users", st.users}, {"records", st.records}, {"items", st.items}, {"templates", st.templates},
                                {"schema_version", st.schema_version}, {"file_bytes", st.file_bytes}}
                     .dump(2)
              << "\n";
    return;
  }
  std::cout << "schema version " << st.schema_version << ", " << st.users << " users, " << st.records << " records, " << st.items
            << " items, " << st.templates << " templates, " << st.file_bytes << " bytes\n";
}

}  // namespace

int DbCommand(int argc, char** argv, int first) {
  const std::vector<OptionSpec> specs = {
      {"db", "PATH", "the database file", "hitf.db"},
      {"json", "", "machine-readable output", ""},
  };
  const std::string usage = "hitf db [--db PATH] init | users | history USER | freq USER | forget USER | export USER | stats [--json]";
  return RunCommand(specs, argc, argv, first, 2, {usage,
      "The persistent per-user store (SQLite: Users -> Records -> Items, Templates).\n"
      "  init           create the database, or migrate an older one\n"
      "  users          list users and their consent flags\n"
      "  history USER   the user's scene snapshots with their items\n"
      "  freq USER      freq(i, r) per object and region, argmax first\n"
      "  forget USER    delete the user with all records, items and templates\n"
      "  export USER    everything stored about the user, as JSON\n"
      "  stats          counts, schema version, file size\n"
      "Only init and forget write; the others open the file read-only."},
      [&](const Args& args) -> int {
    const auto& pos = args.positional();
    if (pos.empty()) throw UsageError("missing action (" + usage + ")");
    const std::string action = pos[0];
    const bool needs_user = action == "history" || action == "freq" || action == "forget" || action == "export";
    const bool known = needs_user || action == "init" || action == "users" || action == "stats";
    if (!known) throw UsageError("unknown action '" + action + "' (valid: init, users, history, freq, forget, export, stats)");
    if (needs_user && pos.size() != 2) throw UsageError(action + " needs exactly one USER");
    if (!needs_user && pos.size() != 1) throw UsageError("unexpected argument '" + pos.back() + "'");
    const std::filesystem::path db = args.Require("db");
    const bool json = args.Flag("json");

    // every action but init first opens the file read-only: a bad file or an unknown user is then
    // reported before anything could change the file
    memory::StoreOptions options;
    options.read_only = action != "init";
    options.create = action == "init";
    std::optional<memory::Store> opened = memory::Store::Open(db, options);
    if (needs_user) opened->GetUser(pos[1]);
    if (action == "forget") {
      opened.reset();
      opened = memory::Store::Open(db, {false, false, false});
    }
    memory::Store& store = *opened;

    if (action == "init") {
      std::cout << "initialised " << db.string() << " (schema version " << memory::Store::kSchemaVersion << ")\n";
    } else if (action == "users") {
      PrintUsers(store, json);
    } else if (action == "history") {
      PrintHistory(store, pos[1], json);
    } else if (action == "freq") {
      PrintFrequency(store, pos[1], json);
    } else if (action == "forget") {
      store.Forget(pos[1]);
      std::cout << "forgot user '" << pos[1] << "' with all their records, items and templates\n";
    } else if (action == "export") {
      std::cout << JsonText(store.ExportUser(pos[1]), 2) << "\n";
    } else {  // stats
      PrintStats(store, json);
    }
    return 0;
  });
}

}  // namespace hitf::app
