# hitf_stats: means with confidence intervals, quantiles, paired differences and the clustered
# bootstrap, sign-flip test and power estimate (no dependencies).
add_library(hitf_stats stats.cc clustered.cc)
target_include_directories(hitf_stats PUBLIC ${HITF_SOURCE_ROOT}/src)
