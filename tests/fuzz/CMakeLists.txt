# libFuzzer target of the model spec reader (BELTCORE_FUZZ=ON, clang). scripts/test.sh
# runs it from the seed corpus in corpus/ for a bounded time; any crash, sanitizer
# finding or exception other than InputError fails it.
add_executable(spec_fuzz spec_fuzz.cpp)
target_link_libraries(spec_fuzz PRIVATE beltcore_spec)
target_compile_options(spec_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(spec_fuzz PRIVATE -fsanitize=fuzzer)
