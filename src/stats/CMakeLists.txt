# hitf_stats: means with confidence intervals, quantiles and paired differences (no dependencies).
add_library(hitf_stats stats.cc)
target_include_directories(hitf_stats PUBLIC ${HITF_SOURCE_ROOT}/src)
