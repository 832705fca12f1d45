// The one source of hitf_precompiled, the target that compiles the precompiled header every other
// target reuses (see the top CMakeLists.txt, "Precompiled headers"); it defines nothing.
