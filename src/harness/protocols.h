// hitf_harness: the benchmark protocols and the episodes the generated ones (paper, sessions) build.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "harness/scripts.h"
#include "harness/users.h"
#include "sim/sim.h"

namespace hitf::harness {

/// The benchmark protocols of `hitf ablation`.
enum class Protocol {
  kPaper,  // the paper's Table 3: a user's own arranged desk, new objects one at a time, only O_new decided
  kTidy,   // scripted multi-user episodes (scenes/episodes), every object decided at each tidy
  kSessions,  // each user's ten sessions with one pool of objects and corrections after each decision: a learning curve
  kOffice,    // working days at a shared desk: enrolled people, strangers and refusers, seats changing hands unannounced
};
/// "paper" | "tidy" | "sessions" | "office"; InputError naming `field` otherwise.
Protocol ParseProtocol(std::string_view name, const std::string& field = "--protocol");
std::string_view ProtocolName(Protocol protocol);

/// How the paper protocol builds its trials (see PaperTrials).
struct PaperTrialOptions {
  int trials_per_user = 3;
  int desk_objects = 8;          // the user's arranged desk
  int new_objects = 3;           // brought one at a time, each decided, executed, then taken away
  int history_sessions = 3;      // earlier sessions (other object subsets) before the trial: S3's β
  int history_pool = 10;         // the objects the earlier sessions draw from (none on the trial desk or new)
  int history_objects = 6;       // objects per earlier session, drawn from the pool
  double inferable_share = 0.7;  // the share of new objects built to have same-rule evidence on the desk
  double handover_share = 0.5;   // the share of trials whose user takes the seat from another user unannounced (a swap)
};

/// The paper protocol's trials for each user, as episode scripts ("paper_<user>_t<k>"), from
/// `seed`: earlier sessions with other objects, then the trial desk arranged by the user's own
/// rules, then the new objects. Deterministic in (users, library, options, seed).
std::vector<EpisodeScript> PaperTrials(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library,
                                       const PaperTrialOptions& options, uint64_t seed);

/// How the sessions protocol builds its episodes (see SessionEpisodes).
struct SessionOptions {
  int sessions = 10;
  int pool_objects = 14;  // the user's own things, which recur across sessions
  int desk_objects = 6;   // set up by the user at the start of each session
  int new_objects = 3;    // brought one at a time, decided, executed, corrected by the user, taken away
};

/// One episode per user ("sessions_<user>"): in each session the user sets up the desk with some of
/// their things, then the others arrive one at a time; each is decided, executed and corrected
/// (`correct`), which S3's β keeps. Steps carry their session number. Deterministic in the inputs.
std::vector<EpisodeScript> SessionEpisodes(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library,
                                           const SessionOptions& options, uint64_t seed);

/// How the office protocol builds its working days (see MakeOffice).
struct OfficeOptions {
  int days = 4;                 // episodes, one working day each
  int enrolled = 12;            // people in the gallery: the profiles' office members, topped up with synthetic identities
  int strangers = 2;            // profile users who were never enrolled (visitors)
  int refusers = 2;             // office members who refused biometric consent (enrolled without a template)
  int visits = 16;              // sittings per day
  int new_objects = 2;          // objects brought per sitting, each decided, executed, then taken away
  int desk_objects = 6;         // the shared desk, arranged by the day's first person
  int history_sessions = 2;     // earlier sessions per consenting member before the day: S3's β
  int history_objects = 5;      // objects per earlier session
  double swap_share = 0.5;      // the share of sittings that take the seat from the person there, unannounced
  double lighting_share = 0.25; // the share of sittings before which the light changes (bright <-> dim)
};

/// The office: the people the days run with (the profiles, refusers with their biometric consent
/// withdrawn, and synthetic gallery members who never sit), who is who, and the days.
struct Office {
  std::map<std::string, UserProfile> people;
  std::vector<std::string> members;       // enrolled with consent, and sitting
  std::vector<std::string> refusers;      // enrolled, biometric consent refused, sitting
  std::vector<std::string> strangers;     // never enrolled, sitting
  std::vector<std::string> gallery_only;  // synthetic identities enrolled with consent who never sit
  std::vector<EpisodeScript> days;
};

/// The office protocol ("office_d<k>"): who is who is drawn from the profiles alone (the same for
/// every seed); the days from `seed`. Each day: the consenting members' earlier sessions (S3's β),
/// the shared desk arranged by the first person, then sittings by members, refusers and strangers
/// (a new task after leaving, or an unannounced swap), light changing between them, and each
/// sitting's new objects decided at once, while the vote may still be deciding. InputError when the
/// profiles cannot staff the office.
Office MakeOffice(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library, const OfficeOptions& options,
                  uint64_t seed);

}  // namespace hitf::harness
