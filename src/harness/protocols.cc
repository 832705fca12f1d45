// The benchmark protocols: the paper protocol's trials and the sessions protocol's episodes.
#include <algorithm>
#include <random>
#include <set>

#include "harness/protocols.h"
#include "common/enum_table.h"
#include "harness/faces.h"
#include "harness/rater.h"

namespace hitf::harness {

namespace {

// a task at the user's own desk: they arrange `desk`, step away and sit down again, so the
// arrangement is the task's O_initial; then the 5 s grace passes. `arrive` is the template step.
void SitDownToOwnDesk(std::vector<EpisodeStep>& steps, const EpisodeStep& arrive, std::vector<std::string> desk) {
  EpisodeStep s = arrive;
  steps.push_back(s);
  s.kind = StepKind::kArrange;
  s.objects = std::move(desk);
  steps.push_back(s);
  s.objects.clear();
  s.kind = StepKind::kLeave;
  steps.push_back(s);
  s.kind = StepKind::kArrive;
  steps.push_back(s);
  s.kind = StepKind::kWait;
  s.seconds = 5.0;
  steps.push_back(s);
}

}  // namespace

constexpr auto kProtocolNames =
    MakeEnumTable<Protocol>({{Protocol::kPaper, "paper"}, {Protocol::kTidy, "tidy"}, {Protocol::kSessions, "sessions"}, {Protocol::kOffice, "office"}});

Protocol ParseProtocol(std::string_view name, const std::string& field) { return kProtocolNames.Parse(name, field, "", "protocol"); }

std::string_view ProtocolName(Protocol protocol) { return kProtocolNames.Name(protocol); }

std::vector<EpisodeScript> SessionEpisodes(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library,
                                           const SessionOptions& o, uint64_t seed) {
  if (o.sessions < 1 || o.desk_objects < 1 || o.new_objects < 1 || o.pool_objects < o.desk_objects + o.new_objects) {
    throw InputError("sessions protocol", "options", "sessions and object counts must be positive, the pool at least desk + new objects");
  }
  if (library.objects().size() < size_t(o.pool_objects)) throw InputError("sessions protocol", "options", "the library is smaller than the pool");
  std::vector<EpisodeScript> out;
  for (const auto& [id, user] : users) {
    std::mt19937_64 rng(SubSeed(seed, "sessions." + id));
    std::vector<std::string> pool;
    for (const auto& obj : library.objects()) pool.push_back(obj.name);
    std::shuffle(pool.begin(), pool.end(), rng);
    pool.resize(size_t(o.pool_objects));
    EpisodeScript e;
    e.name = "sessions_" + id;
    e.seed = SubSeed(seed, e.name);
    e.source = "sessions protocol (generated)";
    for (int session = 1; session <= o.sessions; ++session) {
      auto step = [&, &id = id](StepKind kind, std::string object = "") {
        EpisodeStep st;
        st.kind = kind;
        st.user = id;
        st.object = std::move(object);
        st.session = session;
        return st;
      };
      std::shuffle(pool.begin(), pool.end(), rng);
      // the user sets the desk up with some of their things, steps away and sits down to it
      SitDownToOwnDesk(e.steps, step(StepKind::kArrive), {pool.begin(), pool.begin() + o.desk_objects});
      for (int k = 0; k < o.new_objects; ++k) {
        const std::string& name = pool[size_t(o.desk_objects + k)];
        e.steps.push_back(step(StepKind::kAdd, name));
        e.steps.push_back(step(StepKind::kTidy));
        e.steps.push_back(step(StepKind::kCorrect));
        e.steps.push_back(step(StepKind::kRemove, name));
      }
      e.steps.push_back(step(StepKind::kLeave));
      e.steps.push_back(step(StepKind::kClear));
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<EpisodeScript> PaperTrials(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library,
                                       const PaperTrialOptions& o, uint64_t seed) {
  if (o.trials_per_user < 1 || o.desk_objects < 1 || o.new_objects < 1 || o.history_sessions < 0 || o.history_objects < 1 ||
      o.history_pool < o.history_objects || o.inferable_share < 0 || o.inferable_share > 1 || o.handover_share < 0 || o.handover_share > 1) {
    throw InputError("paper protocol", "options", "trials, desk, new and history object counts must be positive, the history pool "
                                                  "at least a session's objects, and the inferable and handover shares in [0, 1]");
  }
  const size_t needed = size_t(o.desk_objects + o.new_objects + o.history_pool);
  if (library.objects().size() < needed) {
    throw InputError("paper protocol", "options", "the library has " + std::to_string(library.objects().size()) + " objects; a trial needs " +
                                                      std::to_string(needed));
  }
  std::vector<EpisodeScript> out;
  for (const auto& [id, user] : users) {
    std::mt19937_64 rng(SubSeed(seed, "paper.trials." + id));
    for (int t = 0; t < o.trials_per_user; ++t) {
      std::vector<const sim::ObjectInfo*> pool;
      for (const auto& obj : library.objects()) pool.push_back(&obj);
      std::shuffle(pool.begin(), pool.end(), rng);
      auto take = [&](size_t i) {
        const auto* p = pool[i];
        pool.erase(pool.begin() + std::ptrdiff_t(i));
        return p->name;
      };
      std::vector<std::string> desk;
      for (int k = 0; k < o.desk_objects; ++k) desk.push_back(take(0));
      std::set<size_t> desk_rules;
      for (const auto& name : desk) desk_rules.insert(user.RuleIndex(library.Get(name)));
      // new objects: with probability inferable_share one whose rule some desk object shares
      std::vector<std::string> fresh;
      std::bernoulli_distribution inferable(o.inferable_share);
      for (int k = 0; k < o.new_objects; ++k) {
        const bool want = inferable(rng);
        size_t pick = pool.size();
        for (size_t i = 0; i < pool.size() && pick == pool.size(); ++i) {
          if (bool(desk_rules.count(user.RuleIndex(*pool[i]))) == want) pick = i;
        }
        fresh.push_back(take(pick == pool.size() ? 0 : pick));  // none of the wanted kind: the next one
      }
      EpisodeScript e;
      e.name = "paper_" + id + "_t" + std::to_string(t);
      e.seed = SubSeed(seed, e.name);
      e.source = "paper protocol (generated)";
      auto step = [&, &id = id](StepKind kind) {  // (a structured binding is captured by name)
        EpisodeStep st;
        st.kind = kind;
        st.user = id;
        return st;
      };
      // earlier sessions with other objects (subsets of one pool, so habits repeat): what β holds for S3
      std::vector<std::string> history_pool;
      for (int k = 0; k < o.history_pool; ++k) history_pool.push_back(take(0));
      for (int h = 0; h < o.history_sessions; ++h) {
        e.steps.push_back(step(StepKind::kArrive));
        auto arrange = step(StepKind::kArrange);
        std::shuffle(history_pool.begin(), history_pool.end(), rng);
        arrange.objects.assign(history_pool.begin(), history_pool.begin() + o.history_objects);
        e.steps.push_back(std::move(arrange));
        e.steps.push_back(step(StepKind::kLeave));
        e.steps.push_back(step(StepKind::kClear));
        for (size_t k = e.steps.size() - 4; k < e.steps.size(); ++k) e.steps[k].earlier_session = true;
      }
      // the trial: the user arranges the desk and steps away; sitting down again starts the task at
      // their own arrangement (O_initial); after the grace, each new object is decided and taken away
      SitDownToOwnDesk(e.steps, step(StepKind::kArrive), desk);
      // an unannounced change of user (its own stream, so the trials' draws stay as they are):
      // someone else of the same split sits down first, and the user takes the seat from them with
      // no new task; only identity can tell the pipeline who sits now
      std::mt19937_64 handover_rng(SubSeed(seed, "paper.handover." + e.name));
      std::vector<std::string> others;
      for (const auto& [other_id, other] : users) {
        if (other_id != id && other.split == user.split) others.push_back(other_id);
      }
      if (!others.empty() && std::bernoulli_distribution(o.handover_share)(handover_rng)) {
        const std::string other = others[std::uniform_int_distribution<size_t>(0, others.size() - 1)(handover_rng)];
        // SitDownToOwnDesk ended with the user sitting down (arrive) and the grace (wait): the
        // other person sits down instead, and the user takes the seat from them
        const EpisodeStep grace = e.steps.back();
        e.steps.pop_back();
        if (e.steps.back().kind != StepKind::kArrive || grace.kind != StepKind::kWait) throw std::logic_error("PaperTrials: unexpected set-up steps");
        e.steps.back().user = other;
        e.steps.push_back(grace);
        e.steps.push_back(step(StepKind::kSwap));
        e.steps.push_back(grace);
      }
      for (const auto& name : fresh) {
        auto add = step(StepKind::kAdd);
        add.object = name;
        e.steps.push_back(std::move(add));
        e.steps.push_back(step(StepKind::kTidy));
        auto remove = step(StepKind::kRemove);
        remove.object = name;
        e.steps.push_back(std::move(remove));
      }
      e.steps.push_back(step(StepKind::kLeave));
      out.push_back(std::move(e));
    }
  }
  return out;
}

namespace {

// who is who in the office, from the profiles alone: strangers and refusers drawn once, the rest
// members up to the gallery's size, synthetic identities filling the gallery
Office OfficeRoles(const std::map<std::string, UserProfile>& users, const OfficeOptions& o) {
  if (o.days < 1 || o.enrolled < 1 || o.strangers < 0 || o.refusers < 0 || o.visits < 1 || o.new_objects < 1 || o.desk_objects < 1 ||
      o.history_sessions < 0 || o.history_objects < 1 || o.swap_share < 0 || o.swap_share > 1 || o.lighting_share < 0 ||
      o.lighting_share > 1) {
    throw InputError("office protocol", "options", "days, the gallery, visits and object counts must be positive, strangers and "
                                                   "refusers not negative, the shares in [0, 1]");
  }
  if (users.size() < size_t(o.strangers + o.refusers + 1)) {
    throw InputError("office protocol", "users", std::to_string(users.size()) + " profiles cannot staff an office of " +
                                                     std::to_string(o.strangers) + " strangers, " + std::to_string(o.refusers) +
                                                     " refusers and at least one member");
  }
  std::vector<std::string> ids;
  for (const auto& [id, u] : users) ids.push_back(id);
  std::mt19937_64 rng(SubSeed(0, "office.roles"));
  std::shuffle(ids.begin(), ids.end(), rng);
  Office office;
  office.people = users;
  size_t next = 0;
  for (int k = 0; k < o.strangers; ++k) office.strangers.push_back(ids[next++]);
  for (int k = 0; k < o.refusers; ++k) {
    office.refusers.push_back(ids[next]);
    office.people.at(ids[next++]).consent_biometric = false;
  }
  while (next < ids.size() && office.members.size() < size_t(o.enrolled)) office.members.push_back(ids[next++]);
  const int synthetic = o.enrolled - int(office.members.size());
  for (const FaceSubject& subject : SyntheticIdentities("dev", std::max(0, synthetic))) {
    UserProfile p = users.at(office.members.front());  // never sits: its rules are never asked
    p.user_id = p.display_name = "office_" + subject.user_id;
    p.face = subject.face;
    p.consent_biometric = p.consent_history = true;
    p.source = "office protocol (synthetic identity " + subject.user_id + ")";
    p.split.clear();
    office.gallery_only.push_back(p.user_id);
    office.people[p.user_id] = std::move(p);
  }
  for (auto* list : {&office.members, &office.refusers, &office.strangers}) std::sort(list->begin(), list->end());
  return office;
}

// a step of `kind` by `user`
EpisodeStep OfficeStep(StepKind kind, const std::string& user) {
  EpisodeStep st;
  st.kind = kind;
  st.user = user;
  return st;
}

// the members' earlier sessions, each with habits of their own (one pool of theirs, twice a
// session's worth, drawn from `pool`)
void AddEarlierSessions(const Office& office, const OfficeOptions& o, const std::vector<std::string>& pool, std::mt19937_64& rng,
                        EpisodeScript* e) {
  for (const auto& id : office.members) {
    std::vector<std::string> theirs = pool;
    std::shuffle(theirs.begin(), theirs.end(), rng);
    theirs.resize(size_t(2 * o.history_objects));
    for (int h = 0; h < o.history_sessions; ++h) {
      e->steps.push_back(OfficeStep(StepKind::kArrive, id));
      auto arrange = OfficeStep(StepKind::kArrange, id);
      std::shuffle(theirs.begin(), theirs.end(), rng);
      arrange.objects.assign(theirs.begin(), theirs.begin() + o.history_objects);
      e->steps.push_back(std::move(arrange));
      e->steps.push_back(OfficeStep(StepKind::kLeave, id));
      e->steps.push_back(OfficeStep(StepKind::kClear, id));
      for (size_t k = e->steps.size() - 4; k < e->steps.size(); ++k) e->steps[k].earlier_session = true;
    }
  }
}

// one working day: earlier sessions of the consenting members, then the sittings
EpisodeScript OfficeDay(const Office& office, const sim::ObjectLibrary& library, const OfficeOptions& o, uint64_t seed, int day) {
  EpisodeScript e;
  e.name = "office_d" + std::to_string(day);
  e.seed = SubSeed(seed, e.name);
  e.source = "office protocol (generated)";
  for (const auto* list : {&office.members, &office.refusers, &office.gallery_only}) e.enrolled.insert(e.enrolled.end(), list->begin(), list->end());
  std::sort(e.enrolled.begin(), e.enrolled.end());
  std::mt19937_64 rng(SubSeed(seed, "office." + e.name));
  std::vector<std::string> pool;
  for (const auto& obj : library.objects()) pool.push_back(obj.name);
  std::shuffle(pool.begin(), pool.end(), rng);
  if (pool.size() < size_t(o.desk_objects + 2 * o.history_objects + 1)) throw InputError("office protocol", "options", "the library is too small");
  const std::vector<std::string> desk(pool.begin(), pool.begin() + o.desk_objects);
  pool.erase(pool.begin(), pool.begin() + o.desk_objects);
  const auto step = OfficeStep;
  AddEarlierSessions(office, o, pool, rng, &e);
  // the day's sittings
  std::vector<std::string> sitters;
  for (const auto* list : {&office.members, &office.refusers, &office.strangers}) sitters.insert(sitters.end(), list->begin(), list->end());
  std::string seated;
  bool dim = false;
  size_t next_object = 0;
  for (int v = 0; v < o.visits; ++v) {
    std::string person;
    do {
      person = sitters[std::uniform_int_distribution<size_t>(0, sitters.size() - 1)(rng)];
    } while (person == seated && sitters.size() > 1);
    if (v == 0) {
      SitDownToOwnDesk(e.steps, step(StepKind::kArrive, person), desk);
    } else {
      if (std::bernoulli_distribution(o.lighting_share)(rng)) {
        auto light = step(StepKind::kLighting, seated);
        dim = !dim;
        light.preset = dim ? "dim" : "bright";
        e.steps.push_back(std::move(light));
      }
      if (std::bernoulli_distribution(o.swap_share)(rng)) {
        e.steps.push_back(step(StepKind::kSwap, person));  // no grace: the objects come while the vote may still be deciding
      } else {
        e.steps.push_back(step(StepKind::kLeave, seated));
        auto away = step(StepKind::kWait, person);
        away.seconds = 2;
        e.steps.push_back(away);
        e.steps.push_back(step(StepKind::kArrive, person));
        away.seconds = 5;  // a new task: O_new counts from 5 s after it starts
        e.steps.push_back(away);
      }
    }
    seated = person;
    for (int k = 0; k < o.new_objects; ++k) {
      auto add = step(StepKind::kAdd, person);
      add.object = pool[next_object++ % pool.size()];
      auto remove = add;
      remove.kind = StepKind::kRemove;
      e.steps.push_back(std::move(add));
      e.steps.push_back(step(StepKind::kTidy, person));
      e.steps.push_back(std::move(remove));
    }
  }
  e.steps.push_back(step(StepKind::kLeave, seated));
  return e;
}

}  // namespace

Office MakeOffice(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library, const OfficeOptions& options,
                  uint64_t seed) {
  Office office = OfficeRoles(users, options);
  for (int day = 0; day < options.days; ++day) office.days.push_back(OfficeDay(office, library, options, seed, day));
  return office;
}

}  // namespace hitf::harness
