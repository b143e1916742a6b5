# libFuzzer targets (SLABCAST_FUZZ=ON, clang-14; see cmake/Fuzzing.cmake): one per parser of
# untrusted input. corpus/<target>/ holds the committed seeds; tests/ci/fuzz.sh runs each target for
# a bounded time on a copy of them. A crash found becomes a file in the corpus and a unit test.
function(slabcast_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_property(GLOBAL APPEND PROPERTY SLABCAST_FUZZERS ${name})
endfunction()

slabcast_add_fuzzer(fuzz_client_message SOURCES ClientMessageFuzz.cpp LIBS slabcast::stream_settings)
slabcast_add_fuzzer(fuzz_view_codec SOURCES ViewCodecFuzz.cpp LIBS slabcast::proto)
slabcast_add_fuzzer(fuzz_pair_frame SOURCES PairFrameFuzz.cpp LIBS slabcast::payload)
slabcast_add_fuzzer(fuzz_nifti SOURCES NiftiLoaderFuzz.cpp LIBS slabcast::volume)
slabcast_add_fuzzer(fuzz_nrrd SOURCES NrrdLoaderFuzz.cpp LIBS slabcast::volume)
slabcast_add_fuzzer(fuzz_dicom_check SOURCES DicomFileCheckFuzz.cpp LIBS slabcast::volume_dicom)
slabcast_add_fuzzer(fuzz_dicom_reply SOURCES DicomReplyFuzz.cpp LIBS slabcast::volume_dicom)

get_property(fuzzers GLOBAL PROPERTY SLABCAST_FUZZERS)
add_custom_target(slabcast_fuzzers DEPENDS ${fuzzers})
