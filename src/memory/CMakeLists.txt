# hitf_memory: exchange cache, object memory, SQLite store, history policy. The only module that
# includes sqlite3.h; independent of MuJoCo.
add_library(hitf_memory exchange_cache.cc database.cc store.cc history_policy.cc response_cache.cc)
target_include_directories(hitf_memory PUBLIC ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_memory PUBLIC hitf_common PRIVATE SQLite::SQLite3 Threads::Threads)
