/* HiGHS build configuration for the cc-crate build of crates/highs-sys.
 * The same definitions as the upstream CMake build of HiGHS 1.16.0 produces on Linux with
 * its defaults (FAST_BUILD, no zlib, CPU PDLP, no HiPO), and the same as HiGHS's own static
 * HConfig.h.bazel.in, so no configure step is needed. The two HIGHS_HAVE_* probes are
 * made with the compiler's own feature tests instead of a configure run. */
#ifndef HCONFIG_H_
#define HCONFIG_H_

#define FAST_BUILD
#define CUPDLP_CPU
#define HIGHS_SHARED_EXTRAS_LIBRARY
#define CMAKE_BUILD_TYPE "Release"

#if defined(__x86_64__) || defined(__i386__) || defined(_M_X64) || defined(_M_IX86)
#define HIGHS_HAVE_MM_PAUSE
#endif

#ifdef __has_builtin
#if __has_builtin(__builtin_clz) && __has_builtin(__builtin_clzll)
#define HIGHS_HAVE_BUILTIN_CLZ
#endif
#endif

#ifdef _MSC_VER
#define HIGHS_HAVE_BITSCAN_REVERSE
#endif

#define HIGHS_GITHASH "n/a"
#define HIGHS_VERSION_MAJOR 1
#define HIGHS_VERSION_MINOR 16
#define HIGHS_VERSION_PATCH 0

#endif /* HCONFIG_H_ */
