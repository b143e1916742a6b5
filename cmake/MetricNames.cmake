# Turns proto/metrics.json (every metric the server exports: name, type, help) into the C++ header
# slabcast/proto/MetricNames.hpp at configure time, and re-runs when the JSON changes, as
# InteractionConstants.cmake does for the interaction constants. Each entry becomes
# proto::metric::<constant>, a MetricSpec (slabcast/proto/MetricSpec.hpp); ALL_METRICS and
# DERIVED_METRICS list them in the JSON's order for the checks that a name spelt elsewhere exists.
#   slabcast_metric_names(<header path>)

# Sets a variable of each field named after i to its value in entry i of the doc's array `list`;
# help as the text of a C++ string literal.
macro(_slabcast_metric_entry list i)
  foreach(field ${ARGN})
    string(JSON ${field} GET "${doc}" ${list} ${i} ${field})
  endforeach()
  string(REPLACE "\\" "\\\\" help "${help}")
  string(REPLACE "\"" "\\\"" help "${help}")
endmacro()

function(slabcast_metric_names out)
  set(json_path ${CMAKE_SOURCE_DIR}/proto/metrics.json)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${json_path})
  file(READ ${json_path} doc)
  string(CONCAT text "#pragma once\n// Generated from proto/metrics.json by cmake/MetricNames.cmake: edit that file.\n\n"
         "#include <array>\n\n#include \"slabcast/proto/MetricSpec.hpp\"\n\nnamespace slabcast::proto {\n\n"
         "namespace metric {\n\n")
  set(all "")
  string(JSON count LENGTH "${doc}" metrics)
  math(EXPR last "${count} - 1")
  foreach(i RANGE ${last})
    _slabcast_metric_entry(metrics ${i} constant name type help written_by)
    string(APPEND text "// ${written_by}\ninline constexpr MetricSpec ${constant}{\"${name}\", \"${type}\", \"${help}\"};\n")
    string(APPEND all "    &metric::${constant},\n")
  endforeach()
  string(APPEND text "\n}  // namespace metric\n\ninline constexpr std::array<const MetricSpec*, ${count}> ALL_METRICS = {\n"
                     "${all}};\n\n")
  set(derived "")
  string(JSON count LENGTH "${doc}" derived)
  math(EXPR last "${count} - 1")
  foreach(i RANGE ${last})
    _slabcast_metric_entry(derived ${i} constant name from help)
    string(APPEND text "inline constexpr DerivedMetric ${constant}{\"${name}\", &metric::${from}, \"${help}\"};\n")
    string(APPEND derived "    &${constant},\n")
  endforeach()
  string(APPEND text "\ninline constexpr std::array<const DerivedMetric*, ${count}> DERIVED_METRICS = {\n"
                     "${derived}};\n\n}  // namespace slabcast::proto\n")
  file(CONFIGURE OUTPUT ${out} CONTENT "${text}" @ONLY)
endfunction()
