# Turns proto/interaction.json (the interaction constants both clients use) into a C++ header and a
# JavaScript module, at configure time, and re-runs when the JSON changes. Each constant's name
# becomes UPPER_SNAKE and its value is copied as the JSON's text, so both languages parse the same
# decimal literal and agree to the last bit (CMake prints a number with 17 significant digits, which
# reads back as the same double). Members come in name order.
#   slabcast_interaction_constants(CXX <header path>)  or  (JS <module path>)
function(slabcast_interaction_constants kind out)
  set(json_path ${CMAKE_SOURCE_DIR}/proto/interaction.json)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${json_path})
  file(READ ${json_path} doc)
  string(JSON constants GET "${doc}" constants)
  string(JSON count LENGTH "${constants}")
  math(EXPR last "${count} - 1")
  if(kind STREQUAL "CXX")
    string(CONCAT text "#pragma once\n// Generated from proto/interaction.json by cmake/InteractionConstants.cmake: edit that file.\n\n"
           "#include <array>\n#include <string_view>\n#include <utility>\n\nnamespace slabcast::interaction {\n\n")
    set(table "")
  else()
    set(text "// Generated from proto/interaction.json by cmake/InteractionConstants.cmake: edit that file.\n\n")
  endif()
  foreach(i RANGE ${last})
    string(JSON name MEMBER "${constants}" ${i})
    string(JSON value GET "${constants}" ${name} value)
    string(JSON what GET "${constants}" ${name} doc)
    string(TOUPPER ${name} upper)
    if(kind STREQUAL "CXX")
      string(APPEND text "// ${what}\ninline constexpr double ${upper} = ${value};\n")
      string(APPEND table "    std::pair<std::string_view, double>{\"${name}\", ${upper}},\n")
    else()
      string(APPEND text "// ${what}\nexport const ${upper} = ${value};\n")
    endif()
  endforeach()
  if(kind STREQUAL "CXX")
    string(APPEND text "\n// Every constant by its name in the JSON, for the test that the languages agree.\n"
                       "inline constexpr std::array<std::pair<std::string_view, double>, ${count}> ALL = {\n"
                       "${table}};\n\n}  // namespace slabcast::interaction\n")
  endif()
  file(CONFIGURE OUTPUT ${out} CONTENT "${text}" @ONLY)
endfunction()
