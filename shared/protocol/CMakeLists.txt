set(KESTREL_PROTOCOL_SOURCES
  catalog.cc
  datagram.cc
  fragmenter.cc
  key_file.cc
  link_endpoint.cc
  messages.cc
  peer_address.cc
  replay_window.cc
  udp_socket.cc
  wire.cc
)
add_library(kestrel_protocol ${KESTREL_PROTOCOL_SOURCES})
target_include_directories(kestrel_protocol PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_protocol PUBLIC PkgConfig::SODIUM)

if(KESTREL_BUILD_TESTS)
  kestrel_test(protocol_test
    SOURCES catalog_test.cc datagram_test.cc fragmenter_test.cc key_file_test.cc
            link_endpoint_test.cc replay_window_test.cc
    LIBS kestrel_protocol kestrel_testing)
  kestrel_test(protocol_corruption_test SOURCES datagram_corruption_test.cc LIBS kestrel_protocol kestrel_testing)
  # libFuzzer target for the decoder when clang is present (whatever compiles the rest): its own
  # instrumented build of the protocol sources, so libFuzzer sees the decoder's coverage. A short
  # seeded run is a test; longer runs: `datagram_fuzzer -max_total_time=600 CORPUS_DIR`.
  find_program(KESTREL_CLANGXX NAMES clang++ clang++-14)
  if(KESTREL_CLANGXX)
    set(fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/datagram_fuzzer.cc)
    foreach(src ${KESTREL_PROTOCOL_SOURCES})
      list(APPEND fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/${src})
    endforeach()
    add_custom_command(
      OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/datagram_fuzzer
      COMMAND ${KESTREL_CLANGXX} -std=c++17 -g -O1 -fsanitize=fuzzer,address,undefined
              -I${PROJECT_SOURCE_DIR} ${fuzz_sources} ${SODIUM_LDFLAGS} -o datagram_fuzzer
      DEPENDS ${fuzz_sources}
      COMMENT "Building the libFuzzer target datagram_fuzzer with clang"
      VERBATIM)
    add_custom_target(fuzzers ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/datagram_fuzzer)
    add_test(NAME datagram_fuzzer_smoke
             COMMAND ${CMAKE_CURRENT_BINARY_DIR}/datagram_fuzzer -runs=200000 -seed=1)
  endif()
endif()
