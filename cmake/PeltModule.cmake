# pelt_add_module(NAME [PUBLIC deps...] [PRIVATE deps...]): one layer of Pelt (docs/architecture.md), the
# library pelt_NAME built from the folder's src/*.cpp with its public headers under include/, exported and
# aliased as pelt::NAME, with Pelt's warning level.
function(pelt_add_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "PUBLIC;PRIVATE")
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(pelt_${name} ${sources})
  add_library(pelt::${name} ALIAS pelt_${name})
  set_target_properties(pelt_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME pelt_${name}
                                                POSITION_INDEPENDENT_CODE ON)
  target_include_directories(pelt_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(pelt_${name} PUBLIC ${arg_PUBLIC} PRIVATE ${arg_PRIVATE} $<BUILD_INTERFACE:pelt_warnings>)
  install(TARGETS pelt_${name} EXPORT peltTargets)
  install(DIRECTORY include/pelt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
