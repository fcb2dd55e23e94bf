# libFuzzer harnesses for every parser of outside data (SPLATMAP_FUZZ=ON, clang: the whole
# project is then built with -fsanitize=fuzzer-no-link,address,undefined). deploy/fuzz.sh
# builds them, writes the seed corpora (fuzz_seeds plus the repository's configs and the shared
# data's text files) and runs each; findings become regression inputs in tests/fuzz/regressions/.
set(_harnesses
  ply        splatmap_core
  tum_text   splatmap_drivers
  config     splatmap_daemon
  pixels     splatmap_drivers
  image      splatmap_drivers
  lcm        splatmap_bus
  mask_image splatmap_bus)
while(_harnesses)
  list(POP_FRONT _harnesses _name _lib)
  add_executable(fuzz_${_name} fuzz_${_name}.cpp)
  target_link_libraries(fuzz_${_name} PRIVATE ${_lib} splatmap_build_flags)
  target_link_options(fuzz_${_name} PRIVATE -fsanitize=fuzzer)
endwhile()
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE splatmap_bus splatmap_build_flags)
