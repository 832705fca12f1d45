# Sanitizer runtime options for the sanitizer build's test suite and fuzz targets (sourced by
# tools/setup and tools/fuzz, which set `root` to the repository root first).
#
# intercept_tls_get_addr=0: clang 14's runtime (Debian 12) takes a dynamic TLS block for one with
# glibc 2.19's header when its address happens to be 16 bytes past a 4096 boundary, reads the two
# words before it as a range, and LeakSanitizer's tracer then dies at exit ("Tracer caught signal
# 11 ... LeakSanitizer has encountered a fatal error"), at random and without a leak. glibc 2.25
# dropped that header; the runtime's guess is fixed from LLVM 17. With the option off, LeakSanitizer
# does not scan dynamic TLS of dlopen'ed libraries for roots; this project keeps no heap pointer
# only there.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:intercept_tls_get_addr=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions="$root/tools/sanitizers/lsan.supp":print_suppressions=0
