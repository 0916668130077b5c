# pelt_add_shaders(TARGET name SOURCES a.comp b.comp ... INCLUDE_DIRS dir... [VARIANTS src|stem|MACRO ...])
# Compiles each GLSL file with glslangValidator at build time (SPIR-V 1.5: glslang's SPIR-V 1.6 output
# declares workgroup sizes with LocalSizeId, which would need the maintenance4 feature) (with a depfile, so editing an included
# header recompiles its users), embeds the SPIR-V as a uint32_t array in a generated header
# `pelt_spirv/<stem>_<stage>.h` named `pelt_spirv_<stem>_<stage>`, and makes an INTERFACE target that
# puts those headers on the include path. Each VARIANTS entry compiles `src` again with the preprocessor
# macro MACRO defined (to 1) into `pelt_spirv/<stem>_<stage>.h`: one source, two shaders that differ in
# what the macro guards.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

function(pelt_add_shaders)
  cmake_parse_arguments(ARG "" "TARGET" "SOURCES;INCLUDE_DIRS;VARIANTS" ${ARGN})
  set(out_dir ${CMAKE_CURRENT_BINARY_DIR}/spirv_include/pelt_spirv)
  file(MAKE_DIRECTORY ${out_dir})
  set(include_flags)
  foreach(dir ${ARG_INCLUDE_DIRS})
    list(APPEND include_flags -I${dir})
  endforeach()
  set(outputs)
  set(entries)
  foreach(src ${ARG_SOURCES})
    list(APPEND entries "${src}||")
  endforeach()
  list(APPEND entries ${ARG_VARIANTS})
  foreach(entry ${entries})
    string(REPLACE "|" ";" fields "${entry}")
    list(GET fields 0 src)
    list(GET fields 1 variant_stem)
    list(GET fields 2 macro)
    get_filename_component(abs ${src} ABSOLUTE)
    get_filename_component(stem ${src} NAME_WE)
    get_filename_component(ext ${src} LAST_EXT)
    set(defines)
    if(NOT variant_stem STREQUAL "")
      set(stem ${variant_stem})
      set(defines -D${macro}=1)
    endif()
    string(SUBSTRING ${ext} 1 -1 stage)
    set(name pelt_spirv_${stem}_${stage})
    set(header ${out_dir}/${stem}_${stage}.h)
    add_custom_command(
      OUTPUT ${header}
      COMMAND ${GLSLANG_VALIDATOR} --target-env vulkan1.2 -Os ${include_flags} ${defines} --vn ${name}
              --depfile ${header}.d -o ${header} ${abs}
      DEPENDS ${abs}
      DEPFILE ${header}.d
      COMMENT "glslang ${stem}.${stage}"
      VERBATIM)
    list(APPEND outputs ${header})
  endforeach()
  add_custom_target(${ARG_TARGET}_compile DEPENDS ${outputs})
  add_library(${ARG_TARGET} INTERFACE)
  add_dependencies(${ARG_TARGET} ${ARG_TARGET}_compile)
  target_include_directories(${ARG_TARGET} INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/spirv_include>)
endfunction()
