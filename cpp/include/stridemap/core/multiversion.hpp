#pragma once
/// @file
/// STRIDEMAP_MULTIVERSION: compiles a hot numerical function twice, for the
/// x86-64-v3 level (AVX2 and FMA) and for the baseline, and picks one when the
/// library is loaded (GCC's target_clones on Linux x86-64; a plain function
/// elsewhere). The two versions differ in rounding only (FMA contractions), as
/// any vectorised numerical code on different CPUs.
#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && !defined(__clang__)
#define STRIDEMAP_MULTIVERSION __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define STRIDEMAP_MULTIVERSION
#endif
