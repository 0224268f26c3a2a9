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
  kestrel_test(protocol_corruption_test SOURCES datagram_corruption_test.cc LIBS kestrel_protocol)
  # libFuzzer target for the decoder, only when the compiler can build one.
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # Its own instrumented copy of the protocol sources, so libFuzzer sees the decoder's coverage.
    add_executable(datagram_fuzzer datagram_fuzzer.cc ${KESTREL_PROTOCOL_SOURCES})
    target_include_directories(datagram_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_options(datagram_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(datagram_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(datagram_fuzzer PRIVATE PkgConfig::SODIUM)
  endif()
endif()
